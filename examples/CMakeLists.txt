# The core's demo: the paper's studies without a daemon.
add_executable(lugre-paper-demo paper_demo.c)
target_link_libraries(lugre-paper-demo PRIVATE lugre_sim)
