// The runtime's implementations of the OpenXR entry points, one group per file; runtime_entry.cpp
// hands them to the loader through xrGetInstanceProcAddr. Signatures are the specification's.
#pragma once

#include <openxr/openxr.h>
#include <openxr/openxr_platform.h>

namespace cubexr::test_runtime {

// instance.cpp: instance, system, view configurations, enum-to-string.
XRAPI_ATTR XrResult XRAPI_CALL enumerate_instance_extension_properties(
    const char* layerName, uint32_t propertyCapacityInput, uint32_t* propertyCountOutput,
    XrExtensionProperties* properties);
XRAPI_ATTR XrResult XRAPI_CALL create_instance(const XrInstanceCreateInfo* createInfo,
                                               XrInstance* instance);
XRAPI_ATTR XrResult XRAPI_CALL destroy_instance(XrInstance instance);
XRAPI_ATTR XrResult XRAPI_CALL get_instance_properties(XrInstance instance,
                                                       XrInstanceProperties* instanceProperties);
XRAPI_ATTR XrResult XRAPI_CALL result_to_string(XrInstance instance, XrResult value,
                                                char buffer[XR_MAX_RESULT_STRING_SIZE]);
XRAPI_ATTR XrResult XRAPI_CALL structure_type_to_string(XrInstance instance, XrStructureType value,
                                                        char buffer[XR_MAX_STRUCTURE_NAME_SIZE]);
XRAPI_ATTR XrResult XRAPI_CALL get_system(XrInstance instance, const XrSystemGetInfo* getInfo,
                                          XrSystemId* systemId);
XRAPI_ATTR XrResult XRAPI_CALL get_system_properties(XrInstance instance, XrSystemId systemId,
                                                     XrSystemProperties* properties);
XRAPI_ATTR XrResult XRAPI_CALL enumerate_environment_blend_modes(
    XrInstance instance, XrSystemId systemId, XrViewConfigurationType viewConfigurationType,
    uint32_t environmentBlendModeCapacityInput, uint32_t* environmentBlendModeCountOutput,
    XrEnvironmentBlendMode* environmentBlendModes);
XRAPI_ATTR XrResult XRAPI_CALL enumerate_view_configurations(
    XrInstance instance, XrSystemId systemId, uint32_t viewConfigurationTypeCapacityInput,
    uint32_t* viewConfigurationTypeCountOutput, XrViewConfigurationType* viewConfigurationTypes);
XRAPI_ATTR XrResult XRAPI_CALL get_view_configuration_properties(
    XrInstance instance, XrSystemId systemId, XrViewConfigurationType viewConfigurationType,
    XrViewConfigurationProperties* configurationProperties);
XRAPI_ATTR XrResult XRAPI_CALL enumerate_view_configuration_views(
    XrInstance instance, XrSystemId systemId, XrViewConfigurationType viewConfigurationType,
    uint32_t viewCapacityInput, uint32_t* viewCountOutput, XrViewConfigurationView* views);
XRAPI_ATTR XrResult XRAPI_CALL convert_timespec_time_to_time(XrInstance instance,
                                                             const struct timespec* timespecTime,
                                                             XrTime* time);
XRAPI_ATTR XrResult XRAPI_CALL convert_time_to_timespec_time(XrInstance instance, XrTime time,
                                                             struct timespec* timespecTime);

// paths.cpp
XRAPI_ATTR XrResult XRAPI_CALL string_to_path(XrInstance instance, const char* pathString,
                                              XrPath* path);
XRAPI_ATTR XrResult XRAPI_CALL path_to_string(XrInstance instance, XrPath path,
                                              uint32_t bufferCapacityInput,
                                              uint32_t* bufferCountOutput, char* buffer);

// session.cpp: session lifecycle, state machine and events.
XRAPI_ATTR XrResult XRAPI_CALL create_session(XrInstance instance,
                                              const XrSessionCreateInfo* createInfo,
                                              XrSession* session);
XRAPI_ATTR XrResult XRAPI_CALL destroy_session(XrSession session);
XRAPI_ATTR XrResult XRAPI_CALL begin_session(XrSession session,
                                             const XrSessionBeginInfo* beginInfo);
XRAPI_ATTR XrResult XRAPI_CALL end_session(XrSession session);
XRAPI_ATTR XrResult XRAPI_CALL request_exit_session(XrSession session);
XRAPI_ATTR XrResult XRAPI_CALL poll_event(XrInstance instance, XrEventDataBuffer* eventData);

// frame_loop.cpp: frame timing and the (absent) swapchains of a headless session.
XRAPI_ATTR XrResult XRAPI_CALL wait_frame(XrSession session, const XrFrameWaitInfo* frameWaitInfo,
                                          XrFrameState* frameState);
XRAPI_ATTR XrResult XRAPI_CALL begin_frame(XrSession session,
                                           const XrFrameBeginInfo* frameBeginInfo);
XRAPI_ATTR XrResult XRAPI_CALL end_frame(XrSession session, const XrFrameEndInfo* frameEndInfo);
XRAPI_ATTR XrResult XRAPI_CALL enumerate_swapchain_formats(XrSession session,
                                                           uint32_t formatCapacityInput,
                                                           uint32_t* formatCountOutput,
                                                           int64_t* formats);
XRAPI_ATTR XrResult XRAPI_CALL create_swapchain(XrSession session,
                                                const XrSwapchainCreateInfo* createInfo,
                                                XrSwapchain* swapchain);
XRAPI_ATTR XrResult XRAPI_CALL destroy_swapchain(XrSwapchain swapchain);
XRAPI_ATTR XrResult XRAPI_CALL enumerate_swapchain_images(XrSwapchain swapchain,
                                                          uint32_t imageCapacityInput,
                                                          uint32_t* imageCountOutput,
                                                          XrSwapchainImageBaseHeader* images);
XRAPI_ATTR XrResult XRAPI_CALL acquire_swapchain_image(
    XrSwapchain swapchain, const XrSwapchainImageAcquireInfo* acquireInfo, uint32_t* index);
XRAPI_ATTR XrResult XRAPI_CALL wait_swapchain_image(XrSwapchain swapchain,
                                                    const XrSwapchainImageWaitInfo* waitInfo);
XRAPI_ATTR XrResult XRAPI_CALL
release_swapchain_image(XrSwapchain swapchain, const XrSwapchainImageReleaseInfo* releaseInfo);

// spaces.cpp
XRAPI_ATTR XrResult XRAPI_CALL enumerate_reference_spaces(XrSession session,
                                                          uint32_t spaceCapacityInput,
                                                          uint32_t* spaceCountOutput,
                                                          XrReferenceSpaceType* spaces);
XRAPI_ATTR XrResult XRAPI_CALL create_reference_space(XrSession session,
                                                      const XrReferenceSpaceCreateInfo* createInfo,
                                                      XrSpace* space);
XRAPI_ATTR XrResult XRAPI_CALL get_reference_space_bounds_rect(
    XrSession session, XrReferenceSpaceType referenceSpaceType, XrExtent2Df* bounds);
XRAPI_ATTR XrResult XRAPI_CALL create_action_space(XrSession session,
                                                   const XrActionSpaceCreateInfo* createInfo,
                                                   XrSpace* space);
XRAPI_ATTR XrResult XRAPI_CALL locate_space(XrSpace space, XrSpace baseSpace, XrTime time,
                                            XrSpaceLocation* location);
XRAPI_ATTR XrResult XRAPI_CALL destroy_space(XrSpace space);
XRAPI_ATTR XrResult XRAPI_CALL locate_views(XrSession session,
                                            const XrViewLocateInfo* viewLocateInfo,
                                            XrViewState* viewState, uint32_t viewCapacityInput,
                                            uint32_t* viewCountOutput, XrView* views);

// actions.cpp
XRAPI_ATTR XrResult XRAPI_CALL create_action_set(XrInstance instance,
                                                 const XrActionSetCreateInfo* createInfo,
                                                 XrActionSet* actionSet);
XRAPI_ATTR XrResult XRAPI_CALL destroy_action_set(XrActionSet actionSet);
XRAPI_ATTR XrResult XRAPI_CALL create_action(XrActionSet actionSet,
                                             const XrActionCreateInfo* createInfo,
                                             XrAction* action);
XRAPI_ATTR XrResult XRAPI_CALL destroy_action(XrAction action);
XRAPI_ATTR XrResult XRAPI_CALL suggest_interaction_profile_bindings(
    XrInstance instance, const XrInteractionProfileSuggestedBinding* suggestedBindings);
XRAPI_ATTR XrResult XRAPI_CALL
attach_session_action_sets(XrSession session, const XrSessionActionSetsAttachInfo* attachInfo);
XRAPI_ATTR XrResult XRAPI_CALL get_current_interaction_profile(
    XrSession session, XrPath topLevelUserPath, XrInteractionProfileState* interactionProfile);
XRAPI_ATTR XrResult XRAPI_CALL get_action_state_boolean(XrSession session,
                                                        const XrActionStateGetInfo* getInfo,
                                                        XrActionStateBoolean* state);
XRAPI_ATTR XrResult XRAPI_CALL get_action_state_float(XrSession session,
                                                      const XrActionStateGetInfo* getInfo,
                                                      XrActionStateFloat* state);
XRAPI_ATTR XrResult XRAPI_CALL get_action_state_vector2f(XrSession session,
                                                         const XrActionStateGetInfo* getInfo,
                                                         XrActionStateVector2f* state);
XRAPI_ATTR XrResult XRAPI_CALL get_action_state_pose(XrSession session,
                                                     const XrActionStateGetInfo* getInfo,
                                                     XrActionStatePose* state);
XRAPI_ATTR XrResult XRAPI_CALL sync_actions(XrSession session, const XrActionsSyncInfo* syncInfo);
XRAPI_ATTR XrResult XRAPI_CALL enumerate_bound_sources_for_action(
    XrSession session, const XrBoundSourcesForActionEnumerateInfo* enumerateInfo,
    uint32_t sourceCapacityInput, uint32_t* sourceCountOutput, XrPath* sources);
XRAPI_ATTR XrResult XRAPI_CALL get_input_source_localized_name(
    XrSession session, const XrInputSourceLocalizedNameGetInfo* getInfo,
    uint32_t bufferCapacityInput, uint32_t* bufferCountOutput, char* buffer);
XRAPI_ATTR XrResult XRAPI_CALL apply_haptic_feedback(XrSession session,
                                                     const XrHapticActionInfo* hapticActionInfo,
                                                     const XrHapticBaseHeader* hapticFeedback);
XRAPI_ATTR XrResult XRAPI_CALL stop_haptic_feedback(XrSession session,
                                                    const XrHapticActionInfo* hapticActionInfo);

}  // namespace cubexr::test_runtime
