# The MP4 is decoded back with FFmpeg's libraries to check what was written.
tdaher_add_test(render_test SOURCES render_test.cc LIBS tdaher::render tdaher::train PkgConfig::TDAHER_FFMPEG mujoco::mujoco)
