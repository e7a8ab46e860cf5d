#include "io.hpp"

#include <gtest/gtest.h>
