# tests/plot — the time-series plot library (layout, series drawing, ticks, PNG writing).
cubexr_add_test(cubexr_plot_test
  SOURCES time_series_plot_test.cpp nice_ticks_test.cpp series_path_test.cpp
  LIBS cubexr_plot
  LABELS unit)
