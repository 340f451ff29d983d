# What the farm's daemons and client share: the job specification on the wire.
add_library(zc_farm job_spec.cpp)
add_library(zc::farm ALIAS zc_farm)
target_link_libraries(zc_farm PUBLIC zc::render zc::proto zc::util PRIVATE zc::warnings)

# The master's tile scheduling policy, pure computation (also driven by the farm simulator).
add_library(zc_scheduler tile_scheduler.cpp)
add_library(zc::scheduler ALIAS zc_scheduler)
target_include_directories(zc_scheduler PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/../..)
target_link_libraries(zc_scheduler PRIVATE zc::warnings)
