# What the farm's daemons, client and simulator share: the job on the wire and its render
# request (job_spec), and the master's tile scheduling policy, pure computation that the farm
# simulator drives unchanged (tile_scheduler).
add_library(zc_farm job_spec.cpp tile_scheduler.cpp)
add_library(zc::farm ALIAS zc_farm)
target_link_libraries(zc_farm PUBLIC zc::render zc::proto zc::util PRIVATE zc::warnings)
