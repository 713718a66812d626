# cubexr_sim_rig: a simulated cube and its rendered network camera in one process, with the ground
# truth (cubexr sim's camera, cubexr demo, the end-to-end tests, the layer benchmark).
add_library(cubexr_sim_rig STATIC sim_camera_server.cpp sim_rig.cpp)
target_include_directories(cubexr_sim_rig PUBLIC ${CUBEXR_ROOT})
target_link_libraries(cubexr_sim_rig PUBLIC cubexr_fw_host cubexr_sim_camera cubexr_vision
  cubexr_protocol)
cubexr_warnings(cubexr_sim_rig)
