# Every sub-folder with a CMakeLists.txt is a module.
strata_add_modules()
