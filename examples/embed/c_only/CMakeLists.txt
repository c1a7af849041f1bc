# embed.c in a project that enables C alone, against an installed sortlast: the package adds the
# C++ runtime that the static library needs, which a C link would otherwise lack.
cmake_minimum_required(VERSION 3.25)
project(sortlast_embed_c LANGUAGES C)
find_package(sortlast CONFIG REQUIRED)
add_executable(embed_c ../embed.c)
set_target_properties(embed_c PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF)
target_compile_options(embed_c PRIVATE -Wall -Wextra -pedantic -Werror)
target_link_libraries(embed_c PRIVATE sortlast::sortlast m)
