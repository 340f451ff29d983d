# What the farm's daemons and client share: the job specification on the wire.
add_library(zc_farm job_spec.cpp)
add_library(zc::farm ALIAS zc_farm)
target_link_libraries(zc_farm PUBLIC zc::render zc::proto zc::util PRIVATE zc::warnings)
