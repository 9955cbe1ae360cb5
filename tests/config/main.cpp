// The Catch2 main of the config layer's tests (they need no torch and no BLAS).
#define CATCH_CONFIG_MAIN
#include <catch2/catch.hpp>
