binpick_add_test(test_detect_preprocess SOURCES test_detect_preprocess.cpp LIBS binpick::detect binpick::sim binpick::eval)
binpick_add_test(test_detect_stages SOURCES test_detect_stages.cpp LIBS binpick::detect binpick::model binpick::sim binpick::eval)
binpick_add_test(test_detect_sim SOURCES test_detect_sim.cpp LIBS binpick::detect binpick::model binpick::sim binpick::eval)
binpick_add_test(test_detect_plates SOURCES test_detect_plates.cpp LIBS binpick::detect binpick::model binpick::sim binpick::eval)
