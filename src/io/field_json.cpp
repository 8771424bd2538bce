#include "dangerfield/io/field_json.hpp"

#include <cmath>
#include <set>
#include <stdexcept>

#include "dangerfield/io/robot_loader.hpp"
#include "io/obstacle_reader.hpp"
#include "json_checks.hpp"

namespace dangerfield::io {
namespace {

using nlohmann::json;

[[noreturn]] void fail(const std::string& source, const std::string& key, const std::string& what) {
  throw ConfigError(source, 0, key, what);
}

void only_keys(const json& j, const std::string& source, const std::string& key,
               const std::set<std::string>& allowed) {
  if (!j.is_object()) fail(source, key.empty() ? "(document)" : key, "expected a JSON object");
  for (const auto& [k, v] : j.items()) {
    if (allowed.count(k) != 0) continue;
    std::string list;
    for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
    fail(source, key.empty() ? k : key + "." + k, "unknown key; expected one of: " + list);
  }
}

double number(const json& j, const std::string& source, const std::string& key) {
  return json_number(j, source, 0, key);
}

VecX numbers(const json& j, const std::string& source, const std::string& key, int size) {
  const std::string expected = "expected a list of " + std::to_string(size) + " numbers";
  if (!j.is_array()) fail(source, key, expected + ", got " + std::string(j.type_name()));
  if (static_cast<int>(j.size()) != size)
    fail(source, key, expected + ", got " + std::to_string(j.size()));
  VecX v(size);
  for (int i = 0; i < size; ++i)
    v[i] = number(j[static_cast<std::size_t>(i)], source, key + "[" + std::to_string(i) + "]");
  return v;
}

Vec3 vec3(const json& j, const std::string& source, const std::string& key) {
  return numbers(j, source, key, 3);
}

const json& required(const json& j, const std::string& source, const std::string& parent,
                     const char* key) {
  const std::string path = parent.empty() ? key : parent + "." + key;
  if (!j.contains(key)) fail(source, path, "required key is missing");
  return j.at(key);
}

}  // namespace

json vec_json(const Vec3& v) { return json::array({v.x(), v.y(), v.z()}); }
json vec_json(const VecX& v) { return json(std::vector<double>(v.data(), v.data() + v.size())); }

json links_json(const RobotModel& model, const RobotData& data) {
  json links = json::array();
  for (std::size_t i = 0; i < model.links().size(); ++i)
    links.push_back({{"name", model.links()[i].name},
                     {"a", vec_json(data.link_segments[i].a)},
                     {"b", vec_json(data.link_segments[i].b)},
                     {"radius", model.links()[i].radius}});
  return links;
}

FieldParams parse_field_params(const json& j, const std::string& source, const std::string& key,
                               FieldParams p) {
  only_keys(j, source, key,
            {"k1", "k2", "lambda1", "lambda2", "lambda3", "d_min", "quadrature_order"});
  const auto get = [&](const char* name, double& out) {
    if (j.contains(name)) out = number(j.at(name), source, key + "." + name);
  };
  get("k1", p.k1);
  get("k2", p.k2);
  get("lambda1", p.lambda1);
  get("lambda2", p.lambda2);
  get("lambda3", p.lambda3);
  get("d_min", p.d_min);
  if (j.contains("quadrature_order")) {
    const json& o = j.at("quadrature_order");
    if (!o.is_number_integer())
      fail(source, key + ".quadrature_order", "expected an integer in 1..64");
    p.quadrature_order = o.get<int>();
  }
  try {
    p.validate();
  } catch (const Error& e) {
    fail(source, key + "." + e.key(), e.expected());
  }
  return p;
}

namespace {

// One obstacle entry of a JSON document, for read_obstacle().
class JsonObstacle final : public ObstacleFields {
 public:
  JsonObstacle(const json& j, const std::string& source, const std::string& key)
      : j_(j), source_(source), key_(key) {}
  bool has(const char* k) override { return j_.contains(k); }
  std::string text(const char* k) override {
    const json& v = required(j_, source_, key_, k);
    if (!v.is_string()) fail(k, "expected a string");
    return v.get<std::string>();
  }
  double number(const char* k) override {
    return io::number(required(j_, source_, key_, k), source_, path(k));
  }
  Vec3 vec3(const char* k) override {
    return io::vec3(required(j_, source_, key_, k), source_, path(k));
  }
  void only(std::initializer_list<const char*> allowed) override {
    std::set<std::string> keys{"type"};
    for (const char* k : allowed) keys.insert(k);
    only_keys(j_, source_, key_, keys);
  }
  ConfigError error(const char* k, const std::string& what) const override {
    return ConfigError(source_, 0, path(k), what);
  }

 private:
  std::string path(const char* k) const { return *k == 0 ? key_ : key_ + "." + k; }
  const json& j_;
  const std::string& source_;
  const std::string& key_;
};

}  // namespace

Obstacle parse_obstacle(const json& j, const std::string& source, const std::string& key,
                        MeshStore* meshes, const std::filesystem::path& base_dir,
                        bool clouds_elsewhere) {
  if (!j.is_object()) fail(source, key, "expected an obstacle object");
  const json& type = required(j, source, key, "type");
  if (!type.is_string()) fail(source, key + ".type", "expected a string");
  if (!clouds_elsewhere && type == "cloud")
    fail(source, key + ".type",
         "a cloud is not one obstacle here: expected " + obstacle_type_list() +
             " (a cloud is a PointCloud, evaluate's `cloud`)");
  JsonObstacle entry(j, source, key);
  return read_obstacle(entry, type.get<std::string>(), meshes, base_dir,
                       clouds_elsewhere ? "cloud" : nullptr);
}

namespace {

// {"type":"cloud","points":[[x,y,z],...],"weights":[...],"voxel_m":v} into `cloud`.
void parse_cloud(const json& j, const std::string& source, const std::string& key,
                 PointCloud& cloud) {
  only_keys(j, source, key, {"type", "points", "weights", "voxel_m"});
  const json& points = required(j, source, key, "points");
  if (!points.is_array()) fail(source, key + ".points", "expected a list of [x, y, z] (m)");
  PointCloud own;
  own.reserve(points.size());
  for (std::size_t i = 0; i < points.size(); ++i)
    own.push_back(vec3(points[i], source, key + ".points[" + std::to_string(i) + "]"));
  if (j.contains("weights")) {
    const VecX w =
        numbers(j.at("weights"), source, key + ".weights", static_cast<int>(points.size()));
    for (int i = 0; i < w.size(); ++i) {
      if (w[i] < 0.0)
        fail(source, key + ".weights[" + std::to_string(i) + "]", "expected a weight >= 0");
      own.w[static_cast<std::size_t>(i)] = w[i];
    }
  }
  if (j.contains("voxel_m")) {
    const double v = number(j.at("voxel_m"), source, key + ".voxel_m");
    if (!(v > 0.0)) fail(source, key + ".voxel_m", "expected a voxel edge > 0 (m)");
    VoxelFilter filter(v, own.size());
    PointCloud filtered;
    filtered.reserve(own.size());
    if (!filter.filter(own, filtered))
      fail(source, key + ".points", "expected points within 2^20 voxels of the origin");
    own = std::move(filtered);
  }
  for (std::size_t i = 0; i < own.size(); ++i) cloud.push_back(own.point(i), own.w[i]);
}

}  // namespace

FieldQuery parse_field_query_header(const json& doc, const std::string& source) {
  only_keys(doc, source, "", {"robot", "q", "qd", "params", "cloud_params", "obstacles"});
  FieldQuery query;
  if (doc.contains("robot")) {
    if (!doc.at("robot").is_string())
      fail(source, "robot", "expected a robot name or a path to its YAML");
    query.robot = doc.at("robot").get<std::string>();
  }
  if (doc.contains("params")) query.params = parse_field_params(doc.at("params"), source, "params");
  if (doc.contains("cloud_params")) {
    const json& c = doc.at("cloud_params");
    only_keys(c, source, "cloud_params", {"cutoff_m", "exact_ratio", "precision"});
    if (c.contains("cutoff_m")) {
      query.cloud_params.cutoff_m = number(c.at("cutoff_m"), source, "cloud_params.cutoff_m");
      if (!(query.cloud_params.cutoff_m > 0.0))
        fail(source, "cloud_params.cutoff_m", "expected a distance > 0 (m)");
    }
    if (c.contains("exact_ratio")) {
      query.cloud_params.exact_ratio =
          number(c.at("exact_ratio"), source, "cloud_params.exact_ratio");
      if (!(query.cloud_params.exact_ratio >= 0.0))
        fail(source, "cloud_params.exact_ratio", "expected a value >= 0");
    }
    if (c.contains("precision")) {
      const json& p = c.at("precision");
      if (!p.is_string() ||
          !cloud_precision_from_string(p.get<std::string>(), query.cloud_params.precision))
        fail(source, "cloud_params.precision", "expected \"double\" or \"float32\"");
    }
  }
  return query;
}

void parse_field_query_body(const json& doc, const std::string& source, int dof,
                            FieldQuery& query) {
  query.q = numbers(required(doc, source, "", "q"), source, "q", dof);
  query.qd = doc.contains("qd") ? numbers(doc.at("qd"), source, "qd", dof) : VecX::Zero(dof);
  // Sane magnitudes: beyond them the kinematics or the field lose all precision.
  for (int k = 0; k < dof; ++k) {
    if (!(std::abs(query.q[k]) <= kMaxQueryJoint))
      fail(source, "q[" + std::to_string(k) + "]", "expected |q| <= 100 (rad or m)");
    if (!(std::abs(query.qd[k]) <= kMaxQueryJointVelocity))
      fail(source, "qd[" + std::to_string(k) + "]", "expected |qd| <= 1000 (rad/s or m/s)");
  }
  query.obstacles.clear();
  query.obstacle_index.clear();
  if (doc.contains("obstacles")) {
    const json& list = doc.at("obstacles");
    if (!list.is_array()) fail(source, "obstacles", "expected a list of obstacles");
    // Mesh files are relative to the query's file (standard input: the working directory).
    const std::filesystem::path base = std::filesystem::is_regular_file(source)
                                           ? std::filesystem::path(source).parent_path()
                                           : std::filesystem::path();
    for (std::size_t i = 0; i < list.size(); ++i) {
      const std::string key = "obstacles[" + std::to_string(i) + "]";
      if (list[i].is_object() && list[i].contains("type") && list[i].at("type") == "cloud")
        parse_cloud(list[i], source, key, query.cloud);
      else {
        query.obstacles.push_back(parse_obstacle(list[i], source, key, query.meshes.get(), base));
        query.obstacle_index.push_back(static_cast<int>(i));
      }
    }
  }
}

json field_result_json(const RobotModel& model, const RobotData& data, const FieldResult& r,
                       const PointCloud* cloud, const CloudStats* cloud_stats,
                       std::span<const int> obstacle_index) {
  // JSON has no Inf: an answer that overflowed is an error, never a null.
  if (!std::isfinite(r.sdf) || !std::isfinite(r.ddf) || !std::isfinite(r.df) ||
      !r.grad_sdf_q.allFinite() || !r.grad_df_qd.allFinite())
    throw ConfigError("eval", 0, "",
                      "the field overflows double precision (sdf " + std::to_string(r.sdf) +
                          ", ddf " + std::to_string(r.ddf) +
                          "); expected smaller qd, k1, k2 or exponents");
  json out;
  out["sdf"] = r.sdf;
  out["ddf"] = r.ddf;
  out["df"] = r.df;
  out["grad_sdf_q"] = vec_json(r.grad_sdf_q);
  out["grad_df_qd"] = vec_json(r.grad_df_qd);
  out["min_clearance"] = std::isfinite(r.min_clearance) ? json(r.min_clearance) : json(nullptr);
  out["links"] = links_json(model, data);
  json pairs = json::array();
  for (const PairField& p : r.pairs)
    pairs.push_back({{"link", model.links()[static_cast<std::size_t>(p.link)].name},
                     {"obstacle", static_cast<std::size_t>(p.obstacle) < obstacle_index.size()
                                      ? obstacle_index[static_cast<std::size_t>(p.obstacle)]
                                      : p.obstacle},
                     {"point", vec_json(p.point)},
                     {"distance", p.distance},
                     {"clearance", p.clearance},
                     {"sdf", p.sdf},
                     {"ddf", p.ddf}});
  out["pairs"] = pairs;
  if (cloud != nullptr && !cloud->empty()) {
    double weight = 0.0;
    for (const double w : cloud->w) weight += w;
    json c = {{"points", cloud->size()}, {"weight", weight}};
    if (cloud_stats != nullptr)
      c.update({{"pairs_fast", cloud_stats->fast},
                {"pairs_exact", cloud_stats->exact},
                {"pairs_cut", cloud_stats->cut}});
    out["cloud"] = c;
  }
  return out;
}

json parse_json_strict(const std::string& text, const std::string& source) {
  // The keys seen in each open object.
  std::vector<std::set<std::string>> keys;
  std::string duplicate;
  const json::parser_callback_t strict = [&](int, json::parse_event_t event, json& parsed) {
    if (event == json::parse_event_t::object_start) keys.emplace_back();
    if (event == json::parse_event_t::object_end && !keys.empty()) keys.pop_back();
    if (event == json::parse_event_t::key && !keys.empty() && duplicate.empty() &&
        !keys.back().insert(parsed.get<std::string>()).second)
      duplicate = parsed.get<std::string>();
    return true;
  };
  json doc;
  try {
    doc = json::parse(text, strict);
  } catch (const json::exception& e) {  // syntax errors, and numbers out of range (1e999)
    throw ConfigError(source, 0, "", "invalid JSON: " + excerpt(e.what(), 160, false));
  }
  if (!duplicate.empty())
    throw ConfigError(source, 0, excerpt(duplicate),
                      "duplicate key; each key may appear once in an object");
  return doc;
}

FieldAnswer::FieldAnswer(FieldQuery q, RobotModel m)
    : query(std::move(q)),
      model(std::move(m)),
      data(model),
      field(model, query.params, static_cast<int>(query.obstacles.size())),
      result(field.make_result()),
      cloud_workspace(query.cloud.size()) {
  forward_kinematics(model, data, query.q);
  compute_link_jacobians(model, data);
  if (field.evaluate(data, query.qd, query.obstacles, result) != FieldStatus::kOk ||
      field.evaluate_cloud(data, query.qd, query.cloud, query.cloud_params, cloud_workspace, result,
                           true, &cloud_stats) != FieldStatus::kOk)
    throw std::runtime_error("field evaluation failed on validated input");
}

json eval_answer_json(const FieldAnswer& e) {
  json answer = field_result_json(e.model, e.data, e.result, &e.query.cloud, &e.cloud_stats,
                                  e.query.obstacle_index);
  json outside = json::array();
  for (int k = 0; k < e.model.dof(); ++k) {
    const auto& l = e.model.joints()[static_cast<std::size_t>(k)].limits;
    if (e.query.q[k] < l.lower || e.query.q[k] > l.upper) outside.push_back(k);
  }
  answer["within_limits"] = outside.empty();
  answer["joints_outside_limits"] = outside;
  return answer;
}

std::unique_ptr<FieldAnswer> evaluate_field_query(const json& doc, const std::string& source) {
  FieldQuery query = parse_field_query_header(doc, source);
  RobotModel model = load_robot(query.robot);
  parse_field_query_body(doc, source, model.dof(), query);
  return std::make_unique<FieldAnswer>(std::move(query), std::move(model));
}

}  // namespace dangerfield::io
