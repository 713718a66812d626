# The seed's visuo-inertial fusion (core/fusion/seed_fusion, accel_bias_buffer).
cubexr_add_test(seed_fusion_test
  SOURCES seed_fusion_test.cpp accel_bias_buffer_test.cpp
  LIBS cubexr_fusion cubexr_sim
  LABELS unit)
# Its own binary: it replaces the global operator new to count allocations.
cubexr_add_test(seed_fusion_alloc_test
  SOURCES seed_fusion_alloc_test.cpp
  LIBS cubexr_fusion cubexr_sim
  LABELS unit)
