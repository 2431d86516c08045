// Fixture of the layers/catches_upward_include test.
#pragma once
#include "geometry/vec.h"
