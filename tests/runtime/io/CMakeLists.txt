# Reading a whole file (runtime/io): the contents, and the reason when it cannot be read.
fms_add_test(io_test SOURCES read_file_test.cpp LIBS fms_io)
