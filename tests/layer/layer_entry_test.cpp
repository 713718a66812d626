// The built layer library through its C ABI only, as the loader sees it: negotiation, instance
// creation with a fake chain below (what goes down, the time extension, the fallbacks), and
// xrGetInstanceProcAddr.
#include <dlfcn.h>
#include <gtest/gtest.h>

#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include "driver/loader_interfaces.hpp"
#include "tests/support/loader_info.hpp"

namespace {

// ---- the fake chain below the layer ----------------------------------------------------------

struct Below {
  bool offer_time_extension = true;
  bool answer_without_instance = true;  // false: like a layer that needs an instance for anything
  bool refuse_time_extension = false;   // the runtime fails xrCreateInstance when it is enabled
  int create_calls = 0;
  const XrInstanceCreateInfo* last_info = nullptr;
  std::vector<std::string> last_extensions;
  int destroy_calls = 0;
};
Below g_below;
const XrInstance kInstance =
    reinterpret_cast<XrInstance>(static_cast<uintptr_t>(0x7e5700001000ULL));

XrResult XRAPI_CALL below_enumerate(const char*, uint32_t capacity, uint32_t* count,
                                    XrExtensionProperties* properties) {
  std::vector<const char*> names = {"XR_MND_headless"};
  if (g_below.offer_time_extension) names.push_back("XR_KHR_convert_timespec_time");
  *count = static_cast<uint32_t>(names.size());
  if (capacity == 0) return XR_SUCCESS;
  if (capacity < names.size()) return XR_ERROR_SIZE_INSUFFICIENT;
  for (size_t i = 0; i < names.size(); ++i) {
    std::strcpy(properties[i].extensionName, names[i]);
    properties[i].extensionVersion = 1;
  }
  return XR_SUCCESS;
}
XrResult XRAPI_CALL below_destroy_instance(XrInstance) {
  ++g_below.destroy_calls;
  return XR_SUCCESS;
}
XrResult XRAPI_CALL below_convert(XrInstance, const struct timespec*, XrTime* time) {
  *time = 123;
  return XR_SUCCESS;
}
XrResult XRAPI_CALL below_gipa(XrInstance instance, const char* name, PFN_xrVoidFunction* f) {
  *f = nullptr;
  if (instance == XR_NULL_HANDLE) {
    if (!g_below.answer_without_instance) return XR_ERROR_HANDLE_INVALID;
    if (std::strcmp(name, "xrEnumerateInstanceExtensionProperties") == 0) {
      *f = reinterpret_cast<PFN_xrVoidFunction>(&below_enumerate);
      return XR_SUCCESS;
    }
    return XR_ERROR_HANDLE_INVALID;
  }
  if (std::strcmp(name, "xrDestroyInstance") == 0) {
    *f = reinterpret_cast<PFN_xrVoidFunction>(&below_destroy_instance);
    return XR_SUCCESS;
  }
  if (std::strcmp(name, "xrConvertTimespecTimeToTimeKHR") == 0) {
    *f = reinterpret_cast<PFN_xrVoidFunction>(&below_convert);
    return XR_SUCCESS;
  }
  return XR_ERROR_FUNCTION_UNSUPPORTED;
}
XrResult XRAPI_CALL below_create(const XrInstanceCreateInfo* info, const XrApiLayerCreateInfo* li,
                                 XrInstance* instance) {
  ++g_below.create_calls;
  g_below.last_info = info;
  g_below.last_extensions.clear();
  bool time_enabled = false;
  for (uint32_t i = 0; i < info->enabledExtensionCount; ++i) {
    g_below.last_extensions.emplace_back(info->enabledExtensionNames[i]);
    time_enabled |= g_below.last_extensions.back() == "XR_KHR_convert_timespec_time";
  }
  // The layer advanced the chain by one link: it passes down what comes after its own.
  if (li->nextInfo != nullptr) return XR_ERROR_VALIDATION_FAILURE;
  if (time_enabled && g_below.refuse_time_extension) return XR_ERROR_EXTENSION_NOT_PRESENT;
  *instance = kInstance;
  return XR_SUCCESS;
}

// ---- the layer library -----------------------------------------------------------------------

XrInstanceCreateInfo app_info(const std::vector<const char*>& extensions) {
  XrInstanceCreateInfo info{};
  info.type = XR_TYPE_INSTANCE_CREATE_INFO;
  std::strcpy(info.applicationInfo.applicationName, "layer_entry_test");
  info.applicationInfo.apiVersion = XR_CURRENT_API_VERSION;
  info.enabledExtensionCount = static_cast<uint32_t>(extensions.size());
  info.enabledExtensionNames = extensions.data();
  return info;
}

class LayerLibrary : public ::testing::Test {
 protected:
  void SetUp() override {
    g_below = Below{};
    handle_ = dlopen(CUBEXR_LAYER_LIBRARY, RTLD_NOW | RTLD_LOCAL);
    ASSERT_NE(handle_, nullptr) << dlerror();
    negotiate_ = reinterpret_cast<PFN_xrNegotiateLoaderApiLayerInterface>(
        dlsym(handle_, "xrNegotiateLoaderApiLayerInterface"));
    ASSERT_NE(negotiate_, nullptr);
  }
  void TearDown() override {
    if (handle_ != nullptr) dlclose(handle_);
  }

  static XrNegotiateLoaderInfo loader_info() { return cubexr::test::loader_info(XR_CURRENT_LOADER_API_LAYER_VERSION); }
  static XrNegotiateApiLayerRequest request() {
    XrNegotiateApiLayerRequest r{};
    r.structType = XR_LOADER_INTERFACE_STRUCT_API_LAYER_REQUEST;
    r.structVersion = XR_API_LAYER_INFO_STRUCT_VERSION;
    r.structSize = sizeof(XrNegotiateApiLayerRequest);
    return r;
  }
  XrNegotiateApiLayerRequest negotiated() {
    XrNegotiateLoaderInfo info = loader_info();
    XrNegotiateApiLayerRequest r = request();
    EXPECT_EQ(negotiate_(&info, "XR_APILAYER_CUBEXR_instrumented_cube", &r), XR_SUCCESS);
    return r;
  }
  // Creates an instance through the layer with the fake chain below.
  XrResult create(const XrInstanceCreateInfo& info, XrInstance* instance) {
    const XrNegotiateApiLayerRequest r = negotiated();
    gipa_ = r.getInstanceProcAddr;
    XrApiLayerNextInfo next{};
    next.structType = XR_LOADER_INTERFACE_STRUCT_API_LAYER_NEXT_INFO;
    next.structVersion = XR_API_LAYER_NEXT_INFO_STRUCT_VERSION;
    next.structSize = sizeof(XrApiLayerNextInfo);
    std::strcpy(next.layerName, "XR_APILAYER_CUBEXR_instrumented_cube");
    next.nextGetInstanceProcAddr = &below_gipa;
    next.nextCreateApiLayerInstance = &below_create;
    next.next = nullptr;
    XrApiLayerCreateInfo create_info{};
    create_info.structType = XR_LOADER_INTERFACE_STRUCT_API_LAYER_CREATE_INFO;
    create_info.structVersion = XR_API_LAYER_CREATE_INFO_STRUCT_VERSION;
    create_info.structSize = sizeof(XrApiLayerCreateInfo);
    create_info.nextInfo = &next;
    return r.createApiLayerInstance(&info, &create_info, instance);
  }
  // The application asks for XR_MND_headless only; the new handle in instance_.
  XrResult create_headless() { return create(headless_info_, &instance_); }
  XrResult lookup(const char* name, PFN_xrVoidFunction* f) { return gipa_(kInstance, name, f); }
  void destroy() {
    PFN_xrVoidFunction f = nullptr;
    ASSERT_EQ(lookup("xrDestroyInstance", &f), XR_SUCCESS);
    ASSERT_NE(f, reinterpret_cast<PFN_xrVoidFunction>(&below_destroy_instance));  // intercepted
    EXPECT_EQ(reinterpret_cast<PFN_xrDestroyInstance>(f)(kInstance), XR_SUCCESS);
    EXPECT_EQ(g_below.destroy_calls, 1);
  }

  const std::vector<const char*> headless_extensions_ = {"XR_MND_headless"};
  const XrInstanceCreateInfo headless_info_ = app_info(headless_extensions_);
  XrInstance instance_ = XR_NULL_HANDLE;
  void* handle_ = nullptr;
  PFN_xrNegotiateLoaderApiLayerInterface negotiate_ = nullptr;
  PFN_xrGetInstanceProcAddr gipa_ = nullptr;
};

TEST_F(LayerLibrary, ExportsOnlyTheNegotiation) {
  EXPECT_EQ(dlsym(handle_, "xrGetInstanceProcAddr"), nullptr);
  EXPECT_EQ(dlsym(handle_, "xrCreateApiLayerInstance"), nullptr);
}

TEST_F(LayerLibrary, NegotiatesVersionOne) {
  const XrNegotiateApiLayerRequest r = negotiated();
  EXPECT_EQ(r.layerInterfaceVersion, 1u);
  EXPECT_EQ(XR_VERSION_MAJOR(r.layerApiVersion), 1);
  EXPECT_EQ(XR_VERSION_MINOR(r.layerApiVersion), 0);
  EXPECT_NE(r.getInstanceProcAddr, nullptr);
  EXPECT_NE(r.createApiLayerInstance, nullptr);
  // A null layer name is allowed.
  XrNegotiateLoaderInfo info = loader_info();
  XrNegotiateApiLayerRequest r2 = request();
  EXPECT_EQ(negotiate_(&info, nullptr, &r2), XR_SUCCESS);
}

TEST_F(LayerLibrary, RefusesMalformedNegotiation) {
  const auto refuse = [&](XrNegotiateLoaderInfo info, XrNegotiateApiLayerRequest r,
                          const char* name = "XR_APILAYER_CUBEXR_instrumented_cube") {
    EXPECT_EQ(negotiate_(&info, name, &r), XR_ERROR_INITIALIZATION_FAILED);
  };
  XrNegotiateLoaderInfo info = loader_info();
  XrNegotiateApiLayerRequest r = request();
  info.structType = XR_LOADER_INTERFACE_STRUCT_API_LAYER_REQUEST;
  refuse(info, r);
  info = loader_info();
  info.structSize = sizeof(XrNegotiateLoaderInfo) - 8;
  refuse(info, r);
  info = loader_info();
  info.minInterfaceVersion = 2;
  info.maxInterfaceVersion = 3;
  refuse(info, r);
  info = loader_info();
  info.minApiVersion = XR_MAKE_VERSION(2, 0, 0);
  info.maxApiVersion = XR_MAKE_VERSION(2, 1, 0);
  refuse(info, r);
  info = loader_info();
  r.structVersion = 2;
  refuse(info, r);
  r = request();
  refuse(info, r, "XR_APILAYER_SOMEONE_else");
  EXPECT_EQ(negotiate_(nullptr, nullptr, &r), XR_ERROR_INITIALIZATION_FAILED);
}

TEST_F(LayerLibrary, AddsTheTimeExtensionBelowAndHidesItFromTheApp) {
  ASSERT_EQ(create_headless(), XR_SUCCESS);
  EXPECT_EQ(instance_, kInstance);
  EXPECT_EQ(g_below.create_calls, 1);
  EXPECT_EQ(g_below.last_extensions,
            (std::vector<std::string>{"XR_MND_headless", "XR_KHR_convert_timespec_time"}));
  // The application did not enable it: it gets what the runtime would answer it.
  PFN_xrVoidFunction f = reinterpret_cast<PFN_xrVoidFunction>(&below_convert);
  EXPECT_EQ(lookup("xrConvertTimespecTimeToTimeKHR", &f), XR_ERROR_FUNCTION_UNSUPPORTED);
  EXPECT_EQ(f, nullptr);
  // Functions the layer does not wrap come from below, unchanged.
  EXPECT_EQ(lookup("xrWaitFrame", &f), XR_ERROR_FUNCTION_UNSUPPORTED);
  destroy();
}

TEST_F(LayerLibrary, KeepsTheAppsInfoWhenItAskedItself) {
  const std::vector<const char*> extensions = {"XR_KHR_convert_timespec_time"};
  const XrInstanceCreateInfo info = app_info(extensions);
  XrInstance instance = XR_NULL_HANDLE;
  ASSERT_EQ(create(info, &instance), XR_SUCCESS);
  EXPECT_EQ(g_below.last_info, &info);  // the very same structure went down
  PFN_xrVoidFunction f = nullptr;
  ASSERT_EQ(lookup("xrConvertTimespecTimeToTimeKHR", &f), XR_SUCCESS);
  EXPECT_EQ(f, reinterpret_cast<PFN_xrVoidFunction>(&below_convert));
  destroy();
}

TEST_F(LayerLibrary, PassesTheAppsInfoWhenTheRuntimeDoesNotOfferIt) {
  g_below.offer_time_extension = false;
  ASSERT_EQ(create_headless(), XR_SUCCESS);
  EXPECT_EQ(g_below.last_info, &headless_info_);
  EXPECT_EQ(g_below.last_extensions, std::vector<std::string>{"XR_MND_headless"});
  destroy();
}

TEST_F(LayerLibrary, RetriesWithTheAppsInfoWhenTheAdditionIsRefused) {
  g_below.refuse_time_extension = true;
  ASSERT_EQ(create_headless(), XR_SUCCESS);
  EXPECT_EQ(g_below.create_calls, 2);
  EXPECT_EQ(g_below.last_info, &headless_info_);
  PFN_xrVoidFunction f = nullptr;
  // The extension is not enabled below: the runtime's own answer reaches the application.
  EXPECT_EQ(lookup("xrConvertTimespecTimeToTimeKHR", &f), XR_SUCCESS);
  destroy();
}

TEST_F(LayerLibrary, TriesTheAdditionWhenTheChainDoesNotSayWhatItOffers) {
  g_below.answer_without_instance = false;
  ASSERT_EQ(create_headless(), XR_SUCCESS);
  EXPECT_EQ(g_below.create_calls, 1);
  EXPECT_EQ(g_below.last_extensions,
            (std::vector<std::string>{"XR_MND_headless", "XR_KHR_convert_timespec_time"}));
  destroy();
}

TEST_F(LayerLibrary, FallsBackWhenTheSpeculativeAdditionIsRefused) {
  g_below.answer_without_instance = false;
  g_below.offer_time_extension = false;
  g_below.refuse_time_extension = true;
  ASSERT_EQ(create_headless(), XR_SUCCESS);
  EXPECT_EQ(g_below.create_calls, 2);
  EXPECT_EQ(g_below.last_info, &headless_info_);
  destroy();
}

TEST_F(LayerLibrary, RefusesAMalformedLoaderCreateInfo) {
  const XrNegotiateApiLayerRequest r = negotiated();
  const XrInstanceCreateInfo info = app_info({});
  XrInstance instance = XR_NULL_HANDLE;
  XrApiLayerCreateInfo create_info{};
  create_info.structType = XR_LOADER_INTERFACE_STRUCT_API_LAYER_CREATE_INFO;
  create_info.nextInfo = nullptr;
  EXPECT_EQ(r.createApiLayerInstance(&info, &create_info, &instance),
            XR_ERROR_INITIALIZATION_FAILED);
  EXPECT_EQ(r.createApiLayerInstance(&info, nullptr, &instance), XR_ERROR_INITIALIZATION_FAILED);
  EXPECT_EQ(g_below.create_calls, 0);
}

TEST_F(LayerLibrary, UnknownInstancesAreNotAnswered) {
  const XrNegotiateApiLayerRequest r = negotiated();
  PFN_xrVoidFunction f = nullptr;
  EXPECT_EQ(r.getInstanceProcAddr(XR_NULL_HANDLE, "xrCreateSession", &f), XR_ERROR_HANDLE_INVALID);
  EXPECT_EQ(f, nullptr);
  ASSERT_EQ(r.getInstanceProcAddr(XR_NULL_HANDLE, "xrGetInstanceProcAddr", &f), XR_SUCCESS);
  EXPECT_EQ(f, reinterpret_cast<PFN_xrVoidFunction>(r.getInstanceProcAddr));
}

}  // namespace
