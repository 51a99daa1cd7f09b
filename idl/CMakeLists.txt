# idl: the wire contract. Both vendors' code is generated at build time from tdaher.idl into the
# build tree (never committed), so the two can never drift apart:
#   tdaher_idl_fastdds  fastddsgen -> C++ classes + PubSubTypes   <tdaher/idl/fastdds/...>
#   tdaher_idl_cyclone  idlc (C)   -> C structs + descriptors     <tdaher/idl/cyclone/tdaher.h>
# Both outputs are named tdaher.h, so each lives in its own include folder; only dds/src links them.

# idlc emits C with compound literals, which C++ rejects: it must be compiled as C.
enable_language(C)

set(TDAHER_IDL ${CMAKE_CURRENT_SOURCE_DIR}/tdaher.idl)
set(gen_include ${CMAKE_CURRENT_BINARY_DIR}/include)

# A missing generator or runtime fails here, at configure time, saying what to install.
find_package(fastcdr QUIET)
find_package(fastrtps QUIET)
if(NOT fastrtps_FOUND OR NOT fastcdr_FOUND)
  message(FATAL_ERROR "Fast DDS not found (CMake packages fastrtps, fastcdr): install libfastrtps-dev (deploy/setup.sh)")
endif()
find_package(CycloneDDS QUIET)
if(NOT CycloneDDS_FOUND)
  message(FATAL_ERROR "Cyclone DDS not found (CMake package CycloneDDS): install cyclonedds-dev (deploy/setup.sh)")
endif()
# Finds program NAME into the cache variable VAR, or stops configuring naming Debian's PACKAGE.
function(tdaher_require_program var name package)
  find_program(${var} ${name})
  if(NOT ${var} OR NOT EXISTS "${${var}}")
    message(FATAL_ERROR "${name} not found (${var}='${${var}}'): install package ${package}, "
                        "or pass -D${var}=/path/to/${name}")
  endif()
endfunction()
tdaher_require_program(TDAHER_FASTDDSGEN fastddsgen fastddsgen)
find_program(TDAHER_JAVA java)
if(NOT TDAHER_JAVA)
  message(FATAL_ERROR "java not found: fastddsgen is a Java program; install default-jre-headless")
endif()
tdaher_require_program(TDAHER_IDLC idlc cyclonedds-tools)

# Fast DDS. fastddsgen (about 2 s of JVM start-up) reruns only when the IDL changes.
set(fast_dir ${gen_include}/tdaher/idl/fastdds)
set(fast_src ${fast_dir}/tdaher.cxx ${fast_dir}/tdaherPubSubTypes.cxx)
add_custom_command(
  OUTPUT ${fast_src} ${fast_dir}/tdaher.h ${fast_dir}/tdaherPubSubTypes.h
  COMMAND ${CMAKE_COMMAND} -E make_directory ${fast_dir}
  COMMAND ${TDAHER_FASTDDSGEN} -replace -d ${fast_dir} ${TDAHER_IDL}
  DEPENDS ${TDAHER_IDL}
  COMMENT "fastddsgen: Fast DDS types from tdaher.idl"
  VERBATIM)
add_library(tdaher_idl_fastdds STATIC ${fast_src})
add_library(tdaher::idl_fastdds ALIAS tdaher_idl_fastdds)
set_target_properties(tdaher_idl_fastdds PROPERTIES POSITION_INDEPENDENT_CODE ON)
# SYSTEM: generated code is not ours to warn about.
target_include_directories(tdaher_idl_fastdds SYSTEM PUBLIC ${gen_include})
target_link_libraries(tdaher_idl_fastdds PUBLIC fastrtps fastcdr)

# Cyclone DDS. -x final matches the IDL's @final annotations (idlc warns without a default).
set(cyc_dir ${gen_include}/tdaher/idl/cyclone)
add_custom_command(
  OUTPUT ${cyc_dir}/tdaher.c ${cyc_dir}/tdaher.h
  COMMAND ${CMAKE_COMMAND} -E make_directory ${cyc_dir}
  COMMAND ${TDAHER_IDLC} -x final -o ${cyc_dir} ${TDAHER_IDL}
  DEPENDS ${TDAHER_IDL}
  COMMENT "idlc: Cyclone DDS C types from tdaher.idl"
  VERBATIM)
add_library(tdaher_idl_cyclone STATIC ${cyc_dir}/tdaher.c)
add_library(tdaher::idl_cyclone ALIAS tdaher_idl_cyclone)
set_target_properties(tdaher_idl_cyclone PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_include_directories(tdaher_idl_cyclone SYSTEM PUBLIC ${gen_include})
target_link_libraries(tdaher_idl_cyclone PUBLIC CycloneDDS::ddsc)
