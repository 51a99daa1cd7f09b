# render: offscreen MuJoCo rendering (headless EGL) and H.264 MP4 encoding (FFmpeg's libraries);
# videos of test episodes for `tdaher render`.
add_library(tdaher_render src/offscreen.cc src/video.cc src/episode_video.cc)
add_library(tdaher::render ALIAS tdaher_render)
target_include_directories(tdaher_render PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(tdaher_render
  PUBLIC tdaher::envs tdaher::experiment
  PRIVATE PkgConfig::TDAHER_GL PkgConfig::TDAHER_FFMPEG mujoco::mujoco tdaher_warnings)
