# Reading and writing a whole file (runtime/io): the contents, and the reason when it cannot be
# read or written.
fms_add_test(io_test SOURCES read_file_test.cpp write_file_test.cpp LIBS fms_io)
