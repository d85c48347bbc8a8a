# Version and commit of the build, from git (no __DATE__/__TIME__: reproducible builds).
#
#   GTBUILD_VERSION_STRING  "<project version>+<git describe --tags --always --dirty>"
#   GTBUILD_GIT_COMMIT      full commit hash
#
# "-dirty" means tracked files differ from the commit; untracked and ignored
# files (a build directory inside the tree) do not count. Without a .git (a
# container build context, a source tarball) the environment tells:
#   GTBUILD_GIT_COMMIT    the commit hash           (the Dockerfile's build arg)
#   GTBUILD_GIT_DESCRIBE  what `git describe --tags --always --dirty` printed
#   GTBUILD_VERSION       the whole version string (overrides the two above)
# Environment values win over git, so a packager can always say what was built.
set(GTBUILD_GIT_COMMIT "unknown")
set(GTBUILD_VERSION_STRING "${PROJECT_VERSION}")
find_package(Git QUIET)
if(GIT_FOUND AND EXISTS "${CMAKE_SOURCE_DIR}/.git")
  execute_process(COMMAND "${GIT_EXECUTABLE}" rev-parse HEAD
    WORKING_DIRECTORY "${CMAKE_SOURCE_DIR}" OUTPUT_VARIABLE _commit
    OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET RESULT_VARIABLE _rc)
  if(_rc EQUAL 0 AND _commit)
    set(GTBUILD_GIT_COMMIT "${_commit}")
  endif()
  execute_process(COMMAND "${GIT_EXECUTABLE}" describe --tags --always --dirty
    WORKING_DIRECTORY "${CMAKE_SOURCE_DIR}" OUTPUT_VARIABLE _describe
    OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET RESULT_VARIABLE _rc)
  if(_rc EQUAL 0 AND _describe)
    set(GTBUILD_VERSION_STRING "${PROJECT_VERSION}+${_describe}")
  endif()
  # Configure again when HEAD moves (checkout, commit, pull): the version and
  # commit are compile definitions, so a stale configure would publish a wrong
  # provenance. (Edits to tracked files without a commit do not re-run it.)
  foreach(_ref HEAD packed-refs)
    execute_process(COMMAND "${GIT_EXECUTABLE}" rev-parse --path-format=absolute --git-path ${_ref}
      WORKING_DIRECTORY "${CMAKE_SOURCE_DIR}" OUTPUT_VARIABLE _path OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
    if(_path AND EXISTS "${_path}")
      set_property(DIRECTORY "${CMAKE_SOURCE_DIR}" APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS "${_path}")
    endif()
  endforeach()
  execute_process(COMMAND "${GIT_EXECUTABLE}" symbolic-ref -q HEAD
    WORKING_DIRECTORY "${CMAKE_SOURCE_DIR}" OUTPUT_VARIABLE _branch OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
  if(_branch)
    execute_process(COMMAND "${GIT_EXECUTABLE}" rev-parse --path-format=absolute --git-path "${_branch}"
      WORKING_DIRECTORY "${CMAKE_SOURCE_DIR}" OUTPUT_VARIABLE _path OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
    if(_path AND EXISTS "${_path}")
      set_property(DIRECTORY "${CMAKE_SOURCE_DIR}" APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS "${_path}")
    endif()
  endif()
endif()
if(DEFINED ENV{GTBUILD_GIT_COMMIT} AND NOT "$ENV{GTBUILD_GIT_COMMIT}" STREQUAL "")
  set(GTBUILD_GIT_COMMIT "$ENV{GTBUILD_GIT_COMMIT}")
endif()
if(DEFINED ENV{GTBUILD_GIT_DESCRIBE} AND NOT "$ENV{GTBUILD_GIT_DESCRIBE}" STREQUAL "")
  set(GTBUILD_VERSION_STRING "${PROJECT_VERSION}+$ENV{GTBUILD_GIT_DESCRIBE}")
endif()
if(DEFINED ENV{GTBUILD_VERSION} AND NOT "$ENV{GTBUILD_VERSION}" STREQUAL "")
  set(GTBUILD_VERSION_STRING "$ENV{GTBUILD_VERSION}")
endif()
message(STATUS "gtbuild ${GTBUILD_VERSION_STRING}, commit ${GTBUILD_GIT_COMMIT}")
