// The Catch2 v2 main of the adapter tests (kept apart: it is the slow file to compile).
#define CATCH_CONFIG_MAIN
#include <catch2/catch.hpp>
