# dds: the vendor-neutral DDS interface (include/tdaher/dds/dds.h) and its Fast DDS and Cyclone
# DDS backends. Vendor headers and the generated wire types stay private to this library.
add_subdirectory(${PROJECT_SOURCE_DIR}/idl ${PROJECT_BINARY_DIR}/idl)

add_library(tdaher_dds
  src/dds.cc
  src/shm_cleanup.cc
  src/fastdds/participant.cc
  src/cyclone/participant.cc)
add_library(tdaher::dds ALIAS tdaher_dds)
target_include_directories(tdaher_dds PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                           PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(tdaher_dds PRIVATE tdaher_idl_fastdds tdaher_idl_cyclone tdaher::paths tdaher_warnings)
# The default profiles: $TDAHER_DDS_PROFILES, else PREFIX/share/tdaher/dds of an installed binary,
# else the source tree's deploy/dds/<vendor>_local.xml.
# Cyclone's security plugins: Debian's libddsc0 installs them off the loader's path.
set(TDAHER_CYCLONE_SECURITY_DIR "/usr/lib/${CMAKE_LIBRARY_ARCHITECTURE}/libddsc0debian" CACHE PATH
    "Folder of Cyclone DDS's libdds_security_{auth,ac,crypto}.so")
target_compile_definitions(tdaher_dds PRIVATE
  TDAHER_SOURCE_DDS_PROFILE_DIR="${PROJECT_SOURCE_DIR}/deploy/dds"
  TDAHER_CYCLONE_SECURITY_DIR="${TDAHER_CYCLONE_SECURITY_DIR}")
