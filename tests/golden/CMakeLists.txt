# The golden test (issue 36): fixed simulated bins, stored results.
binpick_add_test(test_golden SOURCES test_golden.cpp LIBS binpick::pick binpick::sim binpick::detect binpick::model binpick::eval)
