# The layers as the compiler sees them (README "Architecture"): every public
# header lives in include/gtbuild/<layer>/, the folder of the CMake library
# whose sources implement it (gtbuild_<layer>), and the headers and sources of
# a layer include only the public headers of the layers it links. CMake keeps
# a layer from linking the ones above it; this keeps it from including their
# headers, which inline code and templates could otherwise use unseen.
#   cmake -DSOURCE_DIR=<tree> -P tests/layers.cmake   (ctest: layers.includes)
cmake_minimum_required(VERSION 3.22)
if(NOT SOURCE_DIR)
  message(FATAL_ERROR "usage: cmake -DSOURCE_DIR=<source tree> -P layers.cmake")
endif()

set(layers core config io pipeline synth)
# What each layer may include: itself and what its library links (CMakeLists.txt).
set(allowed_core core)
set(allowed_config core config)
set(allowed_io core config io)
set(allowed_pipeline core config io pipeline)
set(allowed_synth core config io synth)

set(errors "")
file(GLOB flat RELATIVE ${SOURCE_DIR} ${SOURCE_DIR}/include/gtbuild/*.hpp)
foreach(f IN LISTS flat)
  string(APPEND errors "  ${f}: a public header outside the layer folders\n")
endforeach()
file(GLOB entries LIST_DIRECTORIES true RELATIVE ${SOURCE_DIR}/include/gtbuild ${SOURCE_DIR}/include/gtbuild/*)
foreach(entry IN LISTS entries)
  if(IS_DIRECTORY ${SOURCE_DIR}/include/gtbuild/${entry} AND NOT entry IN_LIST layers)
    string(APPEND errors "  include/gtbuild/${entry}/: not a layer (${layers})\n")
  endif()
endforeach()

set(checked 0)
foreach(layer IN LISTS layers)
  file(GLOB_RECURSE files RELATIVE ${SOURCE_DIR}
       ${SOURCE_DIR}/include/gtbuild/${layer}/*.hpp ${SOURCE_DIR}/src/${layer}/*.hpp ${SOURCE_DIR}/src/${layer}/*.cpp)
  if(NOT files)
    string(APPEND errors "  layer ${layer}: no headers or sources found\n")
  endif()
  foreach(f IN LISTS files)
    math(EXPR checked "${checked} + 1")
    file(STRINGS ${SOURCE_DIR}/${f} lines REGEX "^[ \t]*#[ \t]*include[ \t]*[\"<]gtbuild/")
    foreach(line IN LISTS lines)
      string(REGEX REPLACE "^[^\"<]*[\"<]gtbuild/([^\">]*)[\">].*$" "\\1" path "${line}")
      if(NOT path MATCHES "^([a-z_]+)/[a-z_0-9]+\\.hpp$")
        string(APPEND errors "  ${f}: gtbuild/${path} is not in a layer folder\n")
      elseif(NOT CMAKE_MATCH_1 IN_LIST allowed_${layer})
        string(APPEND errors "  ${f}: ${layer} includes gtbuild/${path} (may include: ${allowed_${layer}}; see CMakeLists.txt)\n")
      elseif(NOT EXISTS ${SOURCE_DIR}/include/gtbuild/${path})
        string(APPEND errors "  ${f}: gtbuild/${path} does not exist\n")
      endif()
    endforeach()
  endforeach()
endforeach()

if(errors)
  message(FATAL_ERROR "layer check failed:\n${errors}")
endif()
string(REPLACE ";" ", " names "${layers}")
message(STATUS "layers: ${checked} headers and sources of ${names} include only their own and lower layers")
