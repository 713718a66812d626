# The ESKF (core/fusion/eskf, eskf_fusion) and the mode factory; outages and returns (issue 14),
# one test on a BROAD trial when ../shared is there.
cubexr_add_test(eskf_fusion_test
  SOURCES eskf_test.cpp eskf_outage_test.cpp
  LIBS cubexr_fusion
  LABELS unit)
target_compile_definitions(eskf_fusion_test PRIVATE
  CUBEXR_BROAD_DIR="${CUBEXR_ROOT}/../shared/data/broad")
