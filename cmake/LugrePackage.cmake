# The Debian package: `cpack -G DEB` in a build tree configured with
# -DCMAKE_INSTALL_PREFIX=/usr makes lugred_<version>_<arch>.deb from what `cmake --install`
# lays out. Its Depends come from dpkg-shlibdeps, so `apt-get install ./lugred_*.deb` pulls in
# exactly the runtime libraries (SUNDIALS, libzmq, protobuf-c, libsodium) the binaries need.
set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME lugred)
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGE_CONTACT "lugred developers <lugred@localhost>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY
    "LuGre stick-slip simulation service for a capsule endoscope (daemon, CLI, libraries)")
set(CPACK_PACKAGE_DESCRIPTION
    "lugred holds simulation sessions of a capsule endoscope pulled through a spring under LuGre friction, after the paper 'Modelling and Development of Control Algorithm of Endoscopy'. Clients create, step, reconfigure and snapshot sessions over ZeroMQ (protobuf, CurveZMQ) and follow their traces. This package has lugred, the lugre CLI, the controllers lugre-dwell and lugre-position, and the lugre-sim, lugre-client and lugre-server libraries with headers, pkg-config files and a CMake package.")
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
set(CPACK_DEBIAN_PACKAGE_GENERATE_SHLIBS ON)
# Our own shared libraries are in the package; dpkg-shlibdeps finds them there.
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS_PRIVATE_DIRS ${PROJECT_BINARY_DIR}/lib)
set(CPACK_DEBIAN_PACKAGE_HOMEPAGE "https://localhost/lugred")
set(CPACK_RESOURCE_FILE_LICENSE ${PROJECT_SOURCE_DIR}/LICENSE)
set(CPACK_PACKAGING_INSTALL_PREFIX ${CMAKE_INSTALL_PREFIX})
include(CPack)
