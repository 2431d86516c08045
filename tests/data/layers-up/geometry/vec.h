// Fixture of the layers/catches_upward_include test: geometry must not include scene.
#pragma once
#include "scene/scene.h"
