// installer/install.sh end to end, in a temporary HOME / XDG_DATA_HOME / XDG_CONFIG_HOME (never the
// real home): after `install.sh --user` the real Khronos loader (Debian's libopenxr_loader 1.0.20)
// lists XR_APILAYER_CUBEXR_instrumented_cube and an xrCreateInstance with XR_MND_headless over the
// headless test runtime loads the installed copy of the library; after `--uninstall` the layer is
// not listed, its files and folders are gone and the configuration is kept. Also: an existing
// configuration is never overwritten, a `cmake --install` tree's install.sh needs no build
// directory (--user, and --system into a writable prefix), --dry-run changes nothing, and bad
// usage fails with the usage text.
//
// The loader's other search folders (XDG_DATA_DIRS, XDG_CONFIG_DIRS, XR_API_LAYER_PATH) point at
// an empty folder, so that nothing installed on the machine is listed. The loader reads its
// environment at every call, so each test sets it in SetUp.
#include <gtest/gtest.h>
#include <openxr/openxr.h>
#include <sys/wait.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "tests/support/isolated_xr_home.hpp"
#include "tests/support/scoped_env.hpp"
#include "tests/support/shell.hpp"
#include "tests/support/text_file.hpp"

// LeakSanitizer (asan builds): Debian's loader 1.0.20 leaks a few of its own objects on every
// xrCreateInstance; not the installer's doing. (A hook the sanitizer runtime looks up.)
extern "C" __attribute__((visibility("default"), used)) const char* __lsan_default_suppressions() {
  return "leak:libopenxr_loader.so\n";
}

namespace {

namespace fs = std::filesystem;

constexpr const char* kCubeLayer = "XR_APILAYER_CUBEXR_instrumented_cube";
constexpr const char* kLibraryFile = "libXR_APILAYER_CUBEXR_instrumented_cube.so";
constexpr const char* kManifestFile = "XR_APILAYER_CUBEXR_instrumented_cube.json";
constexpr const char* kImplicitSubdir = "openxr/1/api_layers/implicit.d";
constexpr const char* kBuildHint = "cmake --preset release && cmake --build --preset release";

using cubexr::test::read_text;
using cubexr::test::sh_quote;
using cubexr::test::write_text;
using cubexr::test::ShellResult;

bool contains(const std::string& haystack, const std::string& needle) {
  return haystack.find(needle) != std::string::npos;
}

std::vector<std::string> listed_layers() {
  uint32_t count = 0;
  EXPECT_EQ(xrEnumerateApiLayerProperties(0, &count, nullptr), XR_SUCCESS);
  XrApiLayerProperties blank{};
  blank.type = XR_TYPE_API_LAYER_PROPERTIES;
  std::vector<XrApiLayerProperties> props(count, blank);
  EXPECT_EQ(xrEnumerateApiLayerProperties(count, &count, props.data()), XR_SUCCESS);
  std::vector<std::string> names;
  for (uint32_t i = 0; i < count; ++i) {
    names.emplace_back(props[i].layerName);
  }
  return names;
}

// How many times the loader lists the layer: once per manifest it finds.
long times_listed() {
  const auto names = listed_layers();
  return std::count(names.begin(), names.end(), kCubeLayer);
}

bool layer_listed() { return times_listed() > 0; }

// Creates a headless instance through the loader; reports whether `library` was mapped into the
// process while the instance lived (the loader loaded that copy of the layer), then destroys it.
struct InstanceCheck {
  XrResult created = XR_ERROR_RUNTIME_FAILURE;
  bool library_loaded = false;
};

InstanceCheck create_headless_instance(const fs::path& library) {
  const char* extensions[] = {XR_MND_HEADLESS_EXTENSION_NAME};
  XrInstanceCreateInfo info{};
  info.type = XR_TYPE_INSTANCE_CREATE_INFO;
  std::snprintf(info.applicationInfo.applicationName, XR_MAX_APPLICATION_NAME_SIZE, "%s",
                "cubexr_installer_test");
  info.applicationInfo.apiVersion = XR_CURRENT_API_VERSION;
  info.enabledExtensionCount = 1;
  info.enabledExtensionNames = extensions;
  XrInstance instance = XR_NULL_HANDLE;
  InstanceCheck check;
  check.created = xrCreateInstance(&info, &instance);
  if (check.created == XR_SUCCESS) {
    check.library_loaded = contains(read_text("/proc/self/maps"), library.string());
    xrDestroyInstance(instance);
  }
  return check;
}

class InstallerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    home_ = std::make_unique<cubexr::test::IsolatedXrHome>("cubexr-installer-test",
                                                           CUBEXR_TEST_RUNTIME_MANIFEST);
    root_ = home_->root();
    data_home_ = home_->data_home();
    config_home_ = home_->config_home();
    // The implicit layer loads only with its enable variable (its manifest's enable_environment).
    home_->env().set("CUBEXR_LAYER_ENABLE", std::string("1"));
  }

  void TearDown() override { home_.reset(); }

  // install.sh (the repository's, or another copy) with these arguments, run from `root_` so that
  // nothing depends on the working folder.
  ShellResult install(const std::string& args, const fs::path& script = CUBEXR_INSTALL_SCRIPT) {
    return cubexr::test::run_shell("cd " + sh_quote(root_.string()) + " && " + sh_quote(script.string()) + " " + args);
  }

  static std::string build_dir_arg() { return "--build-dir " + sh_quote(CUBEXR_BUILD_DIR); }

  fs::path user_library() const { return data_home_ / "cubexr" / "lib" / kLibraryFile; }
  fs::path user_manifest() const { return data_home_ / kImplicitSubdir / kManifestFile; }
  fs::path user_config() const { return config_home_ / "cubexr" / "config.json"; }

  std::unique_ptr<cubexr::test::IsolatedXrHome> home_;
  fs::path root_;
  fs::path data_home_;
  fs::path config_home_;
};

TEST_F(InstallerTest, UserInstallIsListedAndLoadedThenUninstalled) {
  ASSERT_FALSE(layer_listed()) << "the isolated loader environment already lists the layer";

  const ShellResult installed = install("--user " + build_dir_arg());
  ASSERT_EQ(installed.status, 0) << installed.output;
  ASSERT_TRUE(fs::is_regular_file(user_library())) << installed.output;
  ASSERT_TRUE(fs::is_regular_file(user_manifest())) << installed.output;
  const std::string manifest = read_text(user_manifest());
  EXPECT_TRUE(contains(manifest, "\"library_path\": \"" + user_library().string() + "\""))
      << manifest;
  EXPECT_FALSE(contains(manifest, "@CUBEXR_")) << manifest;

  EXPECT_TRUE(layer_listed());
  const InstanceCheck check = create_headless_instance(user_library());
  EXPECT_EQ(check.created, XR_SUCCESS);
  EXPECT_TRUE(check.library_loaded) << "the loader did not load " << user_library();

  // The default configuration is copied when the tree has one; otherwise the script says so.
  const fs::path default_config = fs::path(CUBEXR_SOURCE_DIR) / "manifest" / "config-default.json";
  if (fs::exists(default_config)) {
    ASSERT_TRUE(fs::is_regular_file(user_config())) << installed.output;
    EXPECT_EQ(read_text(user_config()), read_text(default_config));
  } else {
    EXPECT_TRUE(contains(installed.output, "no default configuration")) << installed.output;
    write_text(user_config(), "{}\n");  // so that the uninstall below has one to keep
  }
  const std::string config_before = read_text(user_config());

  const ShellResult removed = install("--user --uninstall");
  ASSERT_EQ(removed.status, 0) << removed.output;
  EXPECT_FALSE(layer_listed());
  EXPECT_FALSE(fs::exists(user_library()));
  EXPECT_FALSE(fs::exists(user_manifest()));
  // The folders it created go too (XDG_DATA_HOME did not exist before the install).
  EXPECT_FALSE(fs::exists(data_home_)) << removed.output;
  EXPECT_EQ(read_text(user_config()), config_before);
  EXPECT_TRUE(contains(removed.output, "kept your configuration")) << removed.output;

  // A second uninstall finds nothing and says so.
  const ShellResult again = install("--uninstall");
  EXPECT_EQ(again.status, 0) << again.output;
  EXPECT_TRUE(contains(again.output, "nothing to uninstall")) << again.output;
}

TEST_F(InstallerTest, ExistingConfigurationIsNeverOverwritten) {
  const std::string mine = "{ \"hand\": \"left\" }\n";
  write_text(user_config(), mine);
  for (int round = 0; round < 2; ++round) {
    const ShellResult installed = install(build_dir_arg());  // --user is the default
    ASSERT_EQ(installed.status, 0) << installed.output;
    EXPECT_EQ(read_text(user_config()), mine) << "round " << round;
    EXPECT_TRUE(contains(installed.output, "kept the existing configuration")) << installed.output;
  }
  EXPECT_TRUE(layer_listed());
  const ShellResult removed = install("--uninstall");
  ASSERT_EQ(removed.status, 0) << removed.output;
  EXPECT_EQ(read_text(user_config()), mine);
  EXPECT_FALSE(layer_listed());
}

TEST_F(InstallerTest, InstalledTreeNeedsNoBuildDirectory) {
  // The layer's install rules and the installer's (component Unspecified): the command line
  // (component cli) need not be built for this.
  const fs::path tree = root_ / "tree";
  const ShellResult cmake_install =
      cubexr::test::run_shell(sh_quote(CUBEXR_CMAKE_COMMAND) + " --install " + sh_quote(CUBEXR_BUILD_DIR) +
          " --prefix " + sh_quote(tree.string()) + " --component Unspecified");
  ASSERT_EQ(cmake_install.status, 0) << cmake_install.output;
  const fs::path script = tree / "share" / "cubexr" / "install.sh";
  ASSERT_TRUE(fs::is_regular_file(script)) << cmake_install.output;
  EXPECT_NE(fs::status(script).permissions() & fs::perms::owner_exec, fs::perms::none);
  const std::string tree_manifest = read_text(tree / "share" / kImplicitSubdir / kManifestFile);
  EXPECT_TRUE(contains(tree_manifest, (tree / "").string())) << tree_manifest;

  const ShellResult user = install("--user", script);
  ASSERT_EQ(user.status, 0) << user.output;
  EXPECT_TRUE(contains(read_text(user_manifest()), user_library().string()));
  EXPECT_TRUE(layer_listed());
  const InstanceCheck check = create_headless_instance(user_library());
  EXPECT_EQ(check.created, XR_SUCCESS);
  EXPECT_TRUE(check.library_loaded);
  const ShellResult user_removed = install("--uninstall", script);
  ASSERT_EQ(user_removed.status, 0) << user_removed.output;
  EXPECT_FALSE(layer_listed());
  EXPECT_FALSE(fs::exists(user_library()));

  // --system into a prefix the loader is pointed at (writable, so no root needed).
  const fs::path prefix = root_ / "system";
  home_->env().set("XDG_DATA_DIRS", (prefix / "share").string());
  const ShellResult system = install("--system --prefix " + sh_quote(prefix.string()), script);
  ASSERT_EQ(system.status, 0) << system.output;
  const fs::path system_library = prefix / "lib" / "cubexr" / kLibraryFile;
  EXPECT_TRUE(fs::is_regular_file(system_library));
  EXPECT_TRUE(contains(read_text(prefix / "share" / kImplicitSubdir / kManifestFile),
                       system_library.string()));
  EXPECT_TRUE(layer_listed());
  const ShellResult system_removed =
      install("--system --prefix " + sh_quote(prefix.string()) + " --uninstall", script);
  ASSERT_EQ(system_removed.status, 0) << system_removed.output;
  EXPECT_FALSE(layer_listed());
  EXPECT_FALSE(fs::exists(prefix)) << system_removed.output;
  // The installed tree itself is untouched by either.
  EXPECT_TRUE(fs::is_regular_file(script));

  // A tree whose manifest the loader already reads (as the .deb's /usr/share): no second copy,
  // which the loader would load a second time; the configuration is still installed.
  home_->env().set("XDG_DATA_DIRS", (tree / "share").string());
  ASSERT_EQ(times_listed(), 1);
  fs::remove(user_config());
  const ShellResult registered = install("--user", script);
  ASSERT_EQ(registered.status, 0) << registered.output;
  EXPECT_TRUE(contains(registered.output, "already registered by the installed tree"))
      << registered.output;
  EXPECT_FALSE(fs::exists(user_manifest()));
  EXPECT_FALSE(fs::exists(user_library()));
  EXPECT_EQ(times_listed(), 1);
  if (fs::exists(tree / "share" / "cubexr" / "config-default.json")) {
    EXPECT_TRUE(fs::is_regular_file(user_config())) << registered.output;
  }

  // A build's copy on top of it is installed (asked for with --build-dir), with a warning.
  const ShellResult twice = install(build_dir_arg());
  ASSERT_EQ(twice.status, 0) << twice.output;
  EXPECT_TRUE(contains(twice.output, "would load the layer twice")) << twice.output;
  EXPECT_EQ(times_listed(), 2);
  ASSERT_EQ(install("--uninstall").status, 0);
  EXPECT_EQ(times_listed(), 1);
}

TEST_F(InstallerTest, DryRunChangesNothing) {
  const ShellResult dry = install("--dry-run " + build_dir_arg());
  ASSERT_EQ(dry.status, 0) << dry.output;
  EXPECT_TRUE(contains(dry.output, "would write " + user_manifest().string())) << dry.output;
  EXPECT_FALSE(fs::exists(data_home_));
  EXPECT_FALSE(fs::exists(config_home_));
  EXPECT_FALSE(layer_listed());
}

TEST_F(InstallerTest, BadUsageFailsWithTheUsage) {
  const ShellResult bogus = install("--bogus");
  EXPECT_NE(bogus.status, 0);
  EXPECT_TRUE(contains(bogus.output, "unknown option: --bogus")) << bogus.output;
  EXPECT_TRUE(contains(bogus.output, "usage: install.sh")) << bogus.output;

  for (const char* args : {"--user --system", "--build-dir", "--user --prefix /tmp"}) {
    const ShellResult bad = install(args);
    EXPECT_NE(bad.status, 0) << args;
    EXPECT_TRUE(contains(bad.output, "usage: install.sh")) << args << ": " << bad.output;
  }

  // A build directory without the layer: the error names it and how to build it.
  const fs::path not_built = root_ / "not-built";
  fs::create_directories(not_built);
  const ShellResult missing = install("--build-dir " + sh_quote(not_built.string()));
  EXPECT_NE(missing.status, 0);
  EXPECT_TRUE(contains(missing.output, kLibraryFile)) << missing.output;
  EXPECT_TRUE(contains(missing.output, kBuildHint)) << missing.output;
  EXPECT_FALSE(fs::exists(data_home_));
}

}  // namespace
