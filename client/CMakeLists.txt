# client/: the client library (lib/), the lugre program (cli/), the controllers and the Python
# client. Programs land in the build tree's bin/, as they are laid out when installed.
add_subdirectory(lib)
add_subdirectory(common)
add_subdirectory(cli)
add_subdirectory(python)
add_subdirectory(controllers)
