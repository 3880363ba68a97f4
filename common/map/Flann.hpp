#pragma once
// FLANN 1.9 headers without their warnings; include only from .cpp files (FLANN stays out of
// public headers).
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wpedantic"
#pragma GCC diagnostic ignored "-Wunused-parameter"
#pragma GCC diagnostic ignored "-Wsign-compare"
#pragma GCC diagnostic ignored "-Wdeprecated-declarations"
#include <flann/flann.hpp>
#pragma GCC diagnostic pop
