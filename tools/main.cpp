// cubexr: the command line of the instrumented cube.
#include <malloc.h>
#include <spdlog/cfg/env.h>
#include <spdlog/sinks/ansicolor_sink.h>
#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>

#include "tools/commands.hpp"

int main(int argc, char** argv) {
  // OpenCV's detection allocates ~1 MB buffers per call; above glibc's initial mmap threshold
  // each one is a fresh mmap + page faults, which makes the first frames 4-5x slower. Serve
  // them from the heap instead.
  mallopt(M_MMAP_THRESHOLD, 64 * 1024 * 1024);
  // Logs go to stderr: stdout carries the commands' data (tables, JSON). SPDLOG_LEVEL=debug
  // shows more.
  spdlog::set_default_logger(std::make_shared<spdlog::logger>(
      "cubexr", std::make_shared<spdlog::sinks::ansicolor_stderr_sink_mt>()));
  spdlog::cfg::load_env_levels();

  CLI::App app{"cubexr: the instrumented cube as a tracked OpenXR controller"};
  app.require_subcommand(1);
  cubexr::tools::register_demo(app);
  cubexr::tools::register_sim(app);
  cubexr::tools::register_discover(app);
  cubexr::tools::register_stream(app);
  cubexr::tools::register_attitude(app);
  cubexr::tools::register_calibrate(app);
  cubexr::tools::register_detect(app);
  cubexr::tools::register_view(app);
  cubexr::tools::register_markers(app);
  cubexr::tools::register_render(app);
  cubexr::tools::register_fuse(app);
  cubexr::tools::register_camsim(app);
  cubexr::tools::register_record(app);
  cubexr::tools::register_replay(app);
  cubexr::tools::register_register_camera(app);
  cubexr::tools::register_puzzletime(app);
  cubexr::tools::register_studio(app);
  CLI11_PARSE(app, argc, argv);
  return 0;
}
