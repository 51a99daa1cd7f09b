# The Debian package: `cpack -G DEB` in the build folder (or `cpack --preset default` from the
# source root) after a build. Paths below are relative to the install prefix, /usr in the package:
# the binary in bin/ (app/CMakeLists.txt), its data in share/tdaher/ (found from the binary, see
# paths/include/tdaher/paths/install_dir.h), the docs in share/doc/tdaher/, systemd unit
# templates for cluster hosts in lib/systemd/system/ (docs/cluster.md), the Python module in
# lib/python3/dist-packages/tdaher/ (python/CMakeLists.txt). Tests and benchmarks
# have no install rules and stay out.
install(DIRECTORY envs/assets/fetch/ DESTINATION share/tdaher/assets/fetch)
file(GLOB tdaher_configs CONFIGURE_DEPENDS config/*.yaml)
install(FILES ${tdaher_configs} DESTINATION share/tdaher/config)
file(GLOB tdaher_dds_profiles CONFIGURE_DEPENDS deploy/dds/*.xml)
install(FILES ${tdaher_dds_profiles} DESTINATION share/tdaher/dds)
install(FILES README.md DESTINATION share/doc/tdaher)
install(DIRECTORY docs/ DESTINATION share/doc/tdaher/docs)
install(FILES deploy/systemd/tdaher.env.example DESTINATION share/doc/tdaher/examples)
file(GLOB tdaher_units CONFIGURE_DEPENDS deploy/systemd/*.service)
install(FILES ${tdaher_units} DESTINATION lib/systemd/system)

set(TDAHER_PACKAGE_MAINTAINER "TDAHER maintainers <maintainers@users.noreply.tdaher.example>"
    CACHE STRING "Maintainer field of the Debian package")
set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME tdaher)
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGE_CONTACT "${TDAHER_PACKAGE_MAINTAINER}")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "DDPG + HER + transformed data augmentation on the MuJoCo Fetch tasks")
set(CPACK_PACKAGE_DESCRIPTION [[
The tdaher command: the four MuJoCo Fetch tasks, DDPG with Hindsight
Experience Replay and the transformed data augmentation of Sun & Li, trained
in one process or as replay, learner and actor nodes over DDS (Fast DDS or
Cyclone DDS), on one host or several. With the MJCF assets, the run configs,
the DDS profiles, the docs and the systemd unit templates
tdaher-replay@.service, tdaher-learner@.service and tdaher-actor@.service.]])
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_STRIP_FILES ON)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)  # tdaher_VERSION_ARCH.deb
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_DEBIAN_PACKAGE_MAINTAINER "${TDAHER_PACKAGE_MAINTAINER}")
# Depends: computed by dpkg-shlibdeps (dpkg-dev) from the libraries the binary links, plus
# adduser for the postinst's system user, plplot-driver-cairo (the pngcairo driver `tdaher plot`
# draws with), Mesa's EGL and DRI drivers (`tdaher render`'s OpenGL) and openssl (the command
# `tdaher security init` runs): each is loaded or run at run time, so dpkg-shlibdeps cannot see it.
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
set(CPACK_DEBIAN_PACKAGE_DEPENDS "adduser, plplot-driver-cairo, libegl-mesa0, libgl1-mesa-dri, openssl")
# The Python module (lib/python3/dist-packages/tdaher) is built for this Python's ABI (cpython-311
# on Debian 12) and imports NumPy.
if(TDAHER_PYTHON)
  math(EXPR tdaher_next_python_minor "${Python3_VERSION_MINOR} + 1")
  string(APPEND CPACK_DEBIAN_PACKAGE_DEPENDS ", python3 (>= ${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}), "
         "python3 (<< ${Python3_VERSION_MAJOR}.${tdaher_next_python_minor}), python3-numpy")
endif()
set(CPACK_DEBIAN_PACKAGE_CONTROL_EXTRA
    ${PROJECT_SOURCE_DIR}/deploy/debian/postinst ${PROJECT_SOURCE_DIR}/deploy/debian/prerm ${PROJECT_SOURCE_DIR}/deploy/debian/postrm)
set(CPACK_DEBIAN_PACKAGE_CONTROL_STRICT_PERMISSION TRUE)
include(CPack)
