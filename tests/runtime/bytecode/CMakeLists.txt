fms_add_test(bytecode_test SOURCES loader_test.cpp LIBS fms_bytecode)
