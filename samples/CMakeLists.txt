add_subdirectory(strands)
