binpick_add_test(test_cli SOURCES test_cli.cpp LIBS binpick::core)
add_dependencies(test_cli binpick)
