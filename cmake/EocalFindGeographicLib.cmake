# Debian's GeographicLib ships only a Find module that defines variables
# (/usr/share/cmake/geographiclib/FindGeographicLib.cmake). Prefer a CMake config
# package when one exists; otherwise use the Find module and create the imported
# target GeographicLib::GeographicLib ourselves.
if(NOT TARGET GeographicLib::GeographicLib)
  find_package(GeographicLib CONFIG QUIET)
  if(NOT TARGET GeographicLib::GeographicLib)
    list(APPEND CMAKE_MODULE_PATH /usr/share/cmake/geographiclib)
    find_package(GeographicLib MODULE REQUIRED)
    add_library(GeographicLib::GeographicLib UNKNOWN IMPORTED)
    set_target_properties(GeographicLib::GeographicLib PROPERTIES
      IMPORTED_LOCATION "${GeographicLib_LIBRARIES}"
      INTERFACE_INCLUDE_DIRECTORIES "${GeographicLib_INCLUDE_DIRS}")
  endif()
endif()
