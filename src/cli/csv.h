// CSV of query points for `penumbra irradiance`: the programmatic interface
// researchers script against. Input header x,y,z,nx,ny,nz (any order, extra columns ignored).
#pragma once
#include <string>
#include <vector>

#include "render/estimator.h"

namespace penumbra {

// Throws InputError naming the file and line for missing columns, non-numbers, NaN/inf, or a
// zero normal. Normals are normalized.
std::vector<ShadingPoint> read_points_csv(const std::string& path);

// Writes x,y,z,nx,ny,nz,irradiance,stderr; when any value differs between channels (coloured
// emitters) `irradiance` is the channel mean and irradiance_r,_g,_b and stderr_r,_g,_b follow.
void write_irradiance_csv(const std::string& path, const std::vector<ShadingPoint>& points,
                          const std::vector<Estimate>& values);

}  // namespace penumbra
