# policy_export: a run's trained policy as an ONNX graph (`tdaher export --onnx`), built with
# ONNX's own protobuf classes and checked by its checker (libonnx-dev).
add_library(tdaher_policy_export src/onnx_policy.cc)
add_library(tdaher::policy_export ALIAS tdaher_policy_export)
target_include_directories(tdaher_policy_export PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(tdaher_policy_export PUBLIC tdaher::experiment PRIVATE onnx onnx_proto protobuf::libprotobuf tdaher_warnings)
target_compile_definitions(tdaher_policy_export PRIVATE TDAHER_VERSION="${PROJECT_VERSION}")
