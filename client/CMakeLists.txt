# client/: the client library (lib/), the bridge library (bridge/: lugre bridge and its page),
# the lugre program (cli/), the controllers, the Python client and the Octave/MATLAB client
# (matlab/, when Octave's mkoctfile is there). Programs land in the build tree's bin/, as they
# are laid out when installed.
add_subdirectory(lib)
add_subdirectory(common)
add_subdirectory(bridge)
add_subdirectory(cli)
add_subdirectory(python)
add_subdirectory(controllers)
add_subdirectory(matlab)
