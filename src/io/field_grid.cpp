#include "dangerfield/io/field_grid.hpp"

#include <cmath>
#include <fstream>
#include <stdexcept>

#include "dangerfield/io/field_json.hpp"

namespace dangerfield::io {

using nlohmann::json;

std::array<double, 6> link_bounds(const RobotData& data, double margin_m) {
  const auto& links = data.link_segments;
  Vec3 lo = links[0].a, hi = links[0].a;
  for (const auto& l : links) {
    lo = lo.cwiseMin(l.a).cwiseMin(l.b);
    hi = hi.cwiseMax(l.a).cwiseMax(l.b);
  }
  return {lo.x() - margin_m, hi.x() + margin_m, lo.y() - margin_m,
          hi.y() + margin_m, lo.z() - margin_m, hi.z() + margin_m};
}

FieldGrid make_field_grid(const std::array<double, 6>& bounds, double spacing_m) {
  if (!(spacing_m > 0.0) || !std::isfinite(spacing_m))
    throw Error("resolution", "expected a grid spacing > 0 (m)");
  for (int a = 0; a < 3; ++a)
    if (!(bounds[2 * a] < bounds[2 * a + 1]) || !std::isfinite(bounds[2 * a]) ||
        !std::isfinite(bounds[2 * a + 1]))
      throw Error("bounds", "expected finite min < max on every axis");
  FieldGrid g;
  g.origin = Vec3(bounds[0], bounds[2], bounds[4]);
  g.spacing = spacing_m;
  for (int a = 0; a < 3; ++a) {
    const double cells = std::floor((bounds[2 * a + 1] - bounds[2 * a]) / spacing_m + 1e-9);
    if (cells > 2000)
      throw Error("resolution", "more than 2000 cells along an axis; use a coarser grid");
    g.n[static_cast<std::size_t>(a)] = static_cast<int>(cells) + 1;
  }
  if (static_cast<double>(g.n[0]) * g.n[1] * g.n[2] > 5e7)
    throw Error("resolution", "grid larger than 5e7 points");
  return g;
}

void sample_field(const DangerField& field, const RobotData& data, const VecX& qd, FieldGrid& g) {
  g.sdf.clear();
  g.ddf.clear();
  g.sdf.reserve(g.size());
  g.ddf.reserve(g.size());
  for (int k = 0; k < g.n[2]; ++k)
    for (int j = 0; j < g.n[1]; ++j)
      for (int i = 0; i < g.n[0]; ++i) {
        double s = 0, d = 0;
        field.field_at(data, qd,
                       {g.origin.x() + i * g.spacing, g.origin.y() + j * g.spacing,
                        g.origin.z() + k * g.spacing},
                       &s, &d);
        g.sdf.push_back(static_cast<float>(s));
        g.ddf.push_back(static_cast<float>(d));
      }
}

void write_vtk(const FieldGrid& g, const std::string& robot_name, const std::string& path) {
  // Legacy VTK structured points: ParaView, VisIt and VTK read it.
  std::ofstream vtk(path);
  vtk << "# vtk DataFile Version 3.0\ndangerfield: danger field of " << robot_name
      << " (SDF, DDF, DF)\nASCII\nDATASET STRUCTURED_POINTS\n"
      << "DIMENSIONS " << g.n[0] << " " << g.n[1] << " " << g.n[2] << "\n"
      << "ORIGIN " << g.origin.x() << " " << g.origin.y() << " " << g.origin.z() << "\n"
      << "SPACING " << g.spacing << " " << g.spacing << " " << g.spacing << "\n"
      << "POINT_DATA " << g.sdf.size() << "\n";
  const auto array = [&](const char* name, auto value) {
    vtk << "SCALARS " << name << " float 1\nLOOKUP_TABLE default\n";
    for (std::size_t i = 0; i < g.sdf.size(); ++i) vtk << value(i) << (i % 8 == 7 ? "\n" : " ");
    vtk << "\n";
  };
  array("sdf", [&](std::size_t i) { return g.sdf[i]; });
  array("ddf", [&](std::size_t i) { return g.ddf[i]; });
  array("df", [&](std::size_t i) { return g.sdf[i] + g.ddf[i]; });
  if (!vtk) throw std::runtime_error("cannot write " + path);
}

json field_slices_json(const DangerField& field, const RobotModel& model, const RobotData& data,
                       const VecX& qd, const FieldGrid& g, const Vec3& centre) {
  json slices = json::array();
  const char* names[3] = {"yz", "xz", "xy"};  // normal x, y, z
  for (int normal = 0; normal < 3; ++normal) {
    const int u = normal == 0 ? 1 : 0, v = normal == 2 ? 1 : 2;
    const auto nu = g.n[static_cast<std::size_t>(u)], nv = g.n[static_cast<std::size_t>(v)];
    json values = json::array();
    for (int b = 0; b < nv; ++b) {
      json row = json::array();
      for (int a = 0; a < nu; ++a) {
        Vec3 p = centre;
        p[u] = g.origin[u] + a * g.spacing;
        p[v] = g.origin[v] + b * g.spacing;
        double s = 0, d = 0;
        field.field_at(data, qd, p, &s, &d);
        row.push_back(s + d);
      }
      values.push_back(row);
    }
    slices.push_back({{"name", names[normal]},
                      {"normal_axis", normal},
                      {"offset", centre[normal]},
                      {"u_axis", u},
                      {"v_axis", v},
                      {"u_range", {g.origin[u], g.origin[u] + (nu - 1) * g.spacing}},
                      {"v_range", {g.origin[v], g.origin[v] + (nv - 1) * g.spacing}},
                      {"df", values}});
  }
  json link_list = json::array();
  const auto& links = data.link_segments;
  for (std::size_t i = 0; i < links.size(); ++i) {
    const Vec3 va = data.link_jacobian_a[i] * qd;
    const Vec3 vb = data.link_jacobian_b[i] * qd;
    link_list.push_back({{"name", model.links()[i].name},
                         {"a", vec_json(links[i].a)},
                         {"b", vec_json(links[i].b)},
                         {"va", vec_json(va)},
                         {"vb", vec_json(vb)}});
  }
  return json{{"robot", model.name()}, {"links", link_list}, {"slices", slices}};
}

}  // namespace dangerfield::io
