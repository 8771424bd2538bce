#include "dangerfield/sim/replay.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>

namespace dangerfield::sim {
namespace {

constexpr const char* kDataMarker = "/*@@REPLAY_DATA@@*/";
// A person's points: 4 arm capsules (8), the torso (3), the head (1), 4 leg capsules (8).
constexpr std::size_t kPersonPoints = 20;

std::int16_t mm(double metres) {
  return static_cast<std::int16_t>(std::clamp(std::lround(metres * 1000.0), -32767L, 32767L));
}

void put_point(std::vector<std::int16_t>& out, const Vec3& p) {
  for (int k = 0; k < 3; ++k) out.push_back(mm(p[k]));
}

// RFC 4648 base64 of raw bytes.
std::string base64(const void* data, std::size_t size) {
  static const char* abc = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  const auto* b = static_cast<const std::uint8_t*>(data);
  std::string out;
  out.reserve((size + 2) / 3 * 4);
  for (std::size_t i = 0; i < size; i += 3) {
    const std::uint32_t v = (static_cast<std::uint32_t>(b[i]) << 16) |
                            (i + 1 < size ? static_cast<std::uint32_t>(b[i + 1]) << 8 : 0u) |
                            (i + 2 < size ? static_cast<std::uint32_t>(b[i + 2]) : 0u);
    out += abc[(v >> 18) & 63];
    out += abc[(v >> 12) & 63];
    out += i + 1 < size ? abc[(v >> 6) & 63] : '=';
    out += i + 2 < size ? abc[v & 63] : '=';
  }
  return out;
}

// Typed arrays travel little-endian, as the browser's views read them.
static_assert(std::endian::native == std::endian::little, "the replay's arrays are little-endian");

template <class T>
nlohmann::json array_json(const std::vector<T>& v, const char* type) {
  return {{"type", type}, {"data", base64(v.data(), v.size() * sizeof(T))}};
}

}  // namespace

ReplayRecorder::ReplayRecorder(const RobotModel& model, const Scenario& scenario,
                               ReplayParams params)
    : model_(model),
      scenario_(scenario),
      p_(params),
      field_(model, scenario.generator.field, PersonModel::kMaxPrimitives),
      data_(model),
      slots_(!scenario.people.empty()   ? scenario.people.size()
             : !scenario.replay.empty() ? static_cast<std::size_t>(scenario.max_people)
                                        : 1) {
  if (p_.slice_df_min <= 0.0) p_.slice_df_min = 0.15 * scenario.supervisor.df_inf;
  if (p_.slice_df_max <= p_.slice_df_min) p_.slice_df_max = 2.0 * scenario.supervisor.df_sup;
  for (const std::size_t cap : {p_.max_frames, p_.max_slices})
    if (cap < 2 || cap % 2 != 0)
      throw Error("max_frames, max_slices", "expected even numbers >= 2", "ReplayParams");
}

namespace {

// Keeps the even-numbered items of v, each of `stride` elements.
template <class T>
void keep_even(std::vector<T>& v, std::size_t stride) {
  const std::size_t items = v.size() / stride;
  for (std::size_t i = 0; 2 * i < items; ++i)
    std::copy_n(v.begin() + static_cast<std::ptrdiff_t>(2 * i * stride), stride,
                v.begin() + static_cast<std::ptrdiff_t>(i * stride));
  v.resize((items + 1) / 2 * stride);
}

}  // namespace

void ReplayRecorder::drop_odd_frames() {
  const std::size_t L = model_.links().size();
  keep_even(t_, 1);
  keep_even(df_, 1);
  keep_even(links_mm_, 6 * L);
  keep_even(person_mm_, 3 * kPersonPoints * slots_);
  keep_even(person_valid_, slots_);
  keep_even(state_, 1);
  keep_even(ssm_link_, 1);
  keep_even(ssm_s_, 1);
  keep_even(ssm_mm_, 1);
  keep_even(waypoint_, 1);
  keep_even(share_, L);
  p_.frame_dt_s *= 2.0;
  next_frame_t_ = static_cast<double>(t_.size()) * p_.frame_dt_s;
}

void ReplayRecorder::drop_odd_slices() {
  keep_even(slices_, static_cast<std::size_t>(p_.slice_nx) * static_cast<std::size_t>(p_.slice_ny));
  slice_count_ = (slice_count_ + 1) / 2;
  p_.slice_dt_s *= 2.0;
  next_slice_t_ = static_cast<double>(slice_count_) * p_.slice_dt_s;
}

void ReplayRecorder::observe(const CycleView& c) {
  const CycleRecord& r = c.record;
  if (r.t + 1e-9 < next_frame_t_) return;
  if (t_.size() >= p_.max_frames) drop_odd_frames();
  next_frame_t_ += p_.frame_dt_s;
  const int L = static_cast<int>(model_.links().size());

  // The arm where it is, and its links.
  forward_kinematics(model_, data_, r.q);
  t_.push_back(static_cast<float>(r.t));
  for (const Segment& s : data_.link_segments) {
    put_point(links_mm_, s.a);
    put_point(links_mm_, s.b);
  }
  // Everyone where they are, slot after slot: 4 arm capsules (2 points), the
  // torso, the head, 4 leg capsules (a slot without a person, or legs the
  // body does not have: zeros; the slot not valid without a person).
  const std::size_t per = scenario_.people.empty() && scenario_.body_parts == BodyParts::kPaper
                              ? PersonModel::kPaperPrimitives
                              : PersonModel::kMaxPrimitives;
  for (std::size_t slot = 0; slot < slots_; ++slot) {
    const std::size_t first = slot * per;
    const bool person = c.truth.size() >= first + per;
    person_valid_.push_back(person ? 1 : 0);
    if (!person) {
      person_mm_.insert(person_mm_.end(), 3 * kPersonPoints, 0);
      continue;
    }
    for (std::size_t k = 0; k < PersonModel::kMaxPrimitives; ++k) {
      if (k >= per) {  // no legs
        person_mm_.insert(person_mm_.end(), 3 * 2, 0);
        continue;
      }
      // The layout of PersonModel: std::get throws if it ever changes.
      const Obstacle& o = c.truth[first + k];
      if (k < 4 || k >= 6) {
        put_point(person_mm_, std::get<Capsule>(o).axis.a);
        put_point(person_mm_, std::get<Capsule>(o).axis.b);
      } else if (k == 4) {
        for (const Vec3* v :
             {&std::get<Triangle>(o).a, &std::get<Triangle>(o).b, &std::get<Triangle>(o).c})
          put_point(person_mm_, *v);
      } else {
        put_point(person_mm_, std::get<Sphere>(o).center);
      }
    }
  }
  // S_p about the link point nearest a person (the SSM check's worst pair):
  // its radius (mm, negative when S < S_p), the link, where on it.
  const SsmResult& ssm = c.ssm;
  const bool sp = ssm.valid && ssm.worst_link >= 0;
  ssm_link_.push_back(sp ? static_cast<std::uint8_t>(std::min(ssm.worst_link, 254)) : 255);
  ssm_s_.push_back(
      static_cast<std::uint8_t>(std::lround(255.0 * std::clamp(sp ? ssm.worst_s : 0.0, 0.0, 1.0))));
  const double mm = sp ? std::clamp(1000.0 * ssm.worst.required, 0.0, 32767.0) : 0.0;
  ssm_mm_.push_back(static_cast<std::int16_t>(std::lround(ssm.worst.margin() < 0.0 ? -mm : mm)));
  // The field the generator saw, and each link's share of it.
  const GeneratorOutput& g = c.output.generator;
  df_.push_back(g.field_valid ? static_cast<float>(g.df) : std::numeric_limits<float>::quiet_NaN());
  state_.push_back(static_cast<std::uint8_t>(r.state));
  waypoint_.push_back(static_cast<std::uint8_t>(std::min(r.waypoint, 255)));
  std::vector<double> share(static_cast<std::size_t>(L), 0.0);
  if (g.field_valid && g.df > 0.0)
    for (const PairField& pair : g.field.pairs)
      share[static_cast<std::size_t>(pair.link)] += (pair.sdf + pair.ddf) / g.df;
  for (const double s : share)
    share_.push_back(static_cast<std::uint8_t>(std::lround(255.0 * std::clamp(s, 0.0, 1.0))));

  // The slice of the arm's field at the person's height.
  if (r.t + 1e-9 < next_slice_t_) return;
  if (slice_count_ >= p_.max_slices) drop_odd_slices();
  next_slice_t_ += p_.slice_dt_s;
  compute_link_jacobians(model_, data_);
  const double span = std::log(p_.slice_df_max / p_.slice_df_min);
  for (int j = 0; j < p_.slice_ny; ++j)
    for (int i = 0; i < p_.slice_nx; ++i) {
      const Vec3 point(p_.slice_x0 + (i + 0.5) * (p_.slice_x1 - p_.slice_x0) / p_.slice_nx,
                       p_.slice_y0 + (j + 0.5) * (p_.slice_y1 - p_.slice_y0) / p_.slice_ny,
                       p_.slice_z_m);
      double sdf = 0.0, ddf = 0.0;
      field_.field_at(data_, r.qd, point, &sdf, &ddf);
      const double x = std::log(std::max(sdf + ddf, p_.slice_df_min) / p_.slice_df_min) / span;
      slices_.push_back(static_cast<std::uint8_t>(std::lround(255.0 * std::clamp(x, 0.0, 1.0))));
    }
  ++slice_count_;
}

namespace {

// The viewer's page, and where the run's data goes in it.
std::string read_template(const std::string& template_path, std::size_t* marker) {
  std::ifstream in(template_path);
  if (!in) throw std::runtime_error(template_path + ": the viewer template cannot be read");
  std::stringstream buffer;
  buffer << in.rdbuf();
  std::string page = buffer.str();
  *marker = page.find(kDataMarker);
  if (*marker == std::string::npos)
    throw std::runtime_error(template_path + ": not a viewer template (no data marker)");
  return page;
}

// Suspensions and protective stops, from the transitions.
nlohmann::json transition_bands(const SimSummary& summary) {
  nlohmann::json bands = nlohmann::json::array();
  double from = -1.0;
  SupervisorState in_state = SupervisorState::kStarting;
  for (const Transition& tr : summary.transitions) {
    const bool band_state =
        tr.to == SupervisorState::kSuspended || tr.to == SupervisorState::kProtectiveStop;
    if (from >= 0.0)
      bands.push_back({{"kind", to_string(in_state)}, {"from", from}, {"to", tr.t_s}});
    from = band_state ? tr.t_s : -1.0;
    in_state = tr.to;
  }
  if (from >= 0.0) bands.push_back({{"kind", to_string(in_state)}, {"from", from}, {"to", -1.0}});
  return bands;
}

// The states' names, indexed by the state bytes of the frames.
nlohmann::json state_names() {
  nlohmann::json states = nlohmann::json::array();
  for (const SupervisorState st :
       {SupervisorState::kStarting, SupervisorState::kRunning, SupervisorState::kSuspended,
        SupervisorState::kProtectiveStop, SupervisorState::kDone}) {
    if (static_cast<std::size_t>(st) != states.size())
      throw std::logic_error("replay: SupervisorState values are not 0, 1, 2, ...");
    states.push_back(to_string(st));
  }
  return states;
}

// The cell's fixed obstacles as one triangle soup (mm), drawn once.
std::vector<std::int16_t> cell_triangles_mm(const StaticObstacles& statics) {
  std::vector<Triangle> drawing;
  for (const Obstacle& o : statics.obstacles) append_drawing(o, 0.05, drawing);
  std::vector<std::int16_t> mm;
  for (const Triangle& t : drawing)
    for (const Vec3* v : {&t.a, &t.b, &t.c}) put_point(mm, *v);
  return mm;
}

// The page with the data in its script element: "</" must not appear there
// (a name could hold it).
void write_page(const std::string& path, std::string page, std::size_t marker,
                const nlohmann::json& data) {
  std::string text = data.dump();
  for (std::size_t i = text.find("</"); i != std::string::npos; i = text.find("</", i + 3))
    text.replace(i, 2, "<\\/");
  page.replace(marker, std::char_traits<char>::length(kDataMarker),
               "window.DANGERFIELD_REPLAY = " + text + ";");
  std::ofstream out(path);
  out << page;
  if (!out) throw std::runtime_error(path + ": cannot write");
}

}  // namespace

void ReplayRecorder::write_html(const std::string& path, const std::string& template_path,
                                const SimSummary& summary) const {
  std::size_t marker = 0;
  std::string page = read_template(template_path, &marker);
  using nlohmann::json;
  json links = json::array();
  for (const WireLink& l : model_.links())
    links.push_back({{"name", l.name}, {"radius", l.radius}});
  json waypoints = json::array();
  for (const Waypoint& w : scenario_.task.waypoints) {
    const Vec3 p = w.pose.translation();
    waypoints.push_back({{"name", w.name}, {"position", {p.x(), p.y(), p.z()}}});
  }
  const json bands = transition_bands(summary);
  const json states = state_names();
  const std::vector<std::int16_t> cell_mm = cell_triangles_mm(scenario_.statics);
  // Each slot's radii: a synthetic person's own, a recording's for all.
  json person_radii = json::array();
  for (std::size_t slot = 0; slot < slots_; ++slot) {
    const BodyRadii& r =
        slot < scenario_.people.size() ? scenario_.people[slot].radii : scenario_.replay_radii;
    // Legs the body does not have: radius 0, not drawn.
    const double legs =
        scenario_.people.empty() && scenario_.body_parts == BodyParts::kPaper ? 0.0 : 1.0;
    person_radii.push_back({r.upper_arm, r.forearm, r.upper_arm, r.forearm, 0.0, r.head,
                            legs * r.thigh, legs * r.shank, legs * r.thigh, legs * r.shank});
  }
  const json data = {
      {"version", 2},
      {"cell", {{"names", scenario_.statics.names}, {"triangles", cell_mm.size() / 9}}},
      {"scenario", scenario_.name},
      {"robot", model_.name()},
      {"duration_s", summary.duration_s},
      {"frame_dt", p_.frame_dt_s},
      {"frames", t_.size()},
      {"links", links},
      {"people", slots_},
      {"person_radii", person_radii},
      {"df_sup", scenario_.supervisor.df_sup},
      {"df_inf", scenario_.supervisor.df_inf},
      {"states", states},
      {"waypoints", waypoints},
      {"bands", bands},
      {"slice",
       {{"z", p_.slice_z_m},
        {"x0", p_.slice_x0},
        {"x1", p_.slice_x1},
        {"y0", p_.slice_y0},
        {"y1", p_.slice_y1},
        {"nx", p_.slice_nx},
        {"ny", p_.slice_ny},
        {"dt", p_.slice_dt_s},
        {"count", slice_count_},
        {"df_min", p_.slice_df_min},
        {"df_max", p_.slice_df_max}}},
      {"summary",
       {{"cycles_completed", summary.cycles_completed},
        {"min_clearance_m", summary.min_clearance_m},
        {"max_df", summary.max_df},
        {"contacts", summary.contacts}}},
      {"arrays",
       {{"t", array_json(t_, "f32")},
        {"links_mm", array_json(links_mm_, "i16")},
        {"person_mm", array_json(person_mm_, "i16")},
        {"person_valid", array_json(person_valid_, "u8")},
        {"df", array_json(df_, "f32")},
        {"ssm_link", array_json(ssm_link_, "u8")},
        {"ssm_s", array_json(ssm_s_, "u8")},
        {"ssm_mm", array_json(ssm_mm_, "i16")},
        {"state", array_json(state_, "u8")},
        {"waypoint", array_json(waypoint_, "u8")},
        {"share", array_json(share_, "u8")},
        {"slices", array_json(slices_, "u8")},
        {"cell_mm", array_json(cell_mm, "i16")}}}};
  write_page(path, page, marker, data);
}

}  // namespace dangerfield::sim
