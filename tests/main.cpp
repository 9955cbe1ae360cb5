// The Catch2 main, alone in its translation unit (it is the slow part of catch.hpp).
#define CATCH_CONFIG_MAIN
#include <catch2/catch.hpp>
