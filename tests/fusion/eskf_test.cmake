# The ESKF (core/fusion/eskf, eskf_fusion) and the mode factory.
cubexr_add_test(eskf_fusion_test
  SOURCES eskf_test.cpp
  LIBS cubexr_fusion
  LABELS unit)
