binpick_add_test(test_cli SOURCES test_cli.cpp LIBS binpick::core binpick::io)
add_dependencies(test_cli binpick)
