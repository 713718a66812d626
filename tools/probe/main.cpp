// cubexr-probe: a small headless OpenXR application that prints, as JSON lines, what any
// application sees of the cube (or of whatever controller the runtime offers) through the loader.
#include <spdlog/sinks/ansicolor_sink.h>
#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <cstdlib>
#include <iostream>
#include <memory>

#include "tools/interrupt.hpp"
#include "tools/probe/exit_codes.hpp"
#include "tools/probe/json_line_writer.hpp"
#include "tools/probe/probe_options.hpp"
#include "tools/probe/probe_session.hpp"

// LeakSanitizer (asan builds): Debian's loader 1.0.20 leaks a few of its own objects per
// xrCreateInstance (every stack inside libopenxr_loader.so). A hook the sanitizer runtime looks up;
// unused in other builds.
extern "C" __attribute__((visibility("default"), used)) const char* __lsan_default_suppressions() {
  return "leak:libopenxr_loader.so\n";
}

int main(int argc, char** argv) {
  namespace probe = cubexr::tools::probe;
  // stdout carries only the JSON lines; every diagnostic goes to stderr.
  spdlog::set_default_logger(std::make_shared<spdlog::logger>(
      "cubexr-probe", std::make_shared<spdlog::sinks::ansicolor_stderr_sink_mt>()));

  CLI::App app{
      "cubexr-probe: prints what an OpenXR application sees of the hand's controller "
      "(headless session, XR_MND_headless), one JSON line per output period"};
  probe::ProbeOptions options;
  probe::add_probe_options(app, options);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // --help is a success; every other parse error is bad usage.
    return app.exit(e) == 0 ? probe::kExitOk : probe::kExitUsage;
  }
  spdlog::set_level(spdlog::level::from_str(options.log_level));

  // The cubexr layer's manifest is implicit with an enable_environment variable: the loader
  // loads it for this process only with the variable set (before the loader reads manifests).
  if (!options.without_cube_layer) ::setenv("CUBEXR_LAYER_ENABLE", "1", 0);

  cubexr::tools::install_interrupt_handler();
  probe::JsonLineWriter writer(std::cout);
  probe::ProbeSession session(options, writer);
  return session.run();
}
