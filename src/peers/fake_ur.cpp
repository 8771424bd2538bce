// The fake UR controller: RTDE v2 server, script port, servo program and arm.
#include "dangerfield/peers/fake_ur.hpp"

#include <chrono>
#include <cmath>
#include <cstring>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>
#include <vector>

#include "dangerfield/drivers/rtde.hpp"

namespace dangerfield::peers {

std::string FakeUrReport::to_json() const {
  return nlohmann::json{
      {"connections", connections},
      {"states_sent", states_sent},
      {"inputs_received", inputs_received},
      {"malformed_inputs", malformed_inputs},
      {"scripts_received", scripts_received},
      {"keepalive_stops", keepalive_stops},
      {"protective_stops", protective_stops},
      {"limit_violations", limit_violations},
      {"max_speed_ratio", max_speed_ratio},
      {"moved_while_stopped", moved_while_stopped},
      {"ticks_behind", ticks_behind},
      {"max_behind_s", max_behind_s},
      {"final_q", std::vector<double>(final_q.data(), final_q.data() + final_q.size())}}
      .dump(2);
}

namespace {

namespace rtde = drivers::rtde;
using Clock = std::chrono::steady_clock;
constexpr double kTick = rtde::kControllerPeriodS;
constexpr int kRegisters = 48;

// One variable of a recipe: which, and for registers which number.
struct Field {
  enum Kind {
    kTimestamp,
    kActualQ,
    kActualQd,
    kTargetQ,
    kRobotMode,
    kSafetyMode,
    kRuntimeState,
    kSpeedScaling,
    kTcpForce,
    kOutputInt,
    kInputInt,
    kInputDouble
  } kind;
  int index = 0;
};

// "input_int_register_24" -> 24 if `name` is prefix + a number 0-47.
int register_number(const std::string& name, const std::string& prefix) {
  if (name.rfind(prefix, 0) != 0 || name.size() == prefix.size() || name.size() > prefix.size() + 2)
    return -1;
  int n = 0;
  for (std::size_t i = prefix.size(); i < name.size(); ++i) {
    if (name[i] < '0' || name[i] > '9') return -1;
    n = 10 * n + (name[i] - '0');
  }
  return n < kRegisters ? n : -1;
}

std::vector<std::string> split(std::string_view text) {
  std::vector<std::string> out;
  std::string cur;
  for (char c : text) {
    if (c == ',') {
      out.push_back(cur);
      cur.clear();
    } else {
      cur += c;
    }
  }
  out.push_back(cur);
  return out;
}

}  // namespace

class FakeUrController::Impl {
 public:
  std::uint16_t rtde_port() const noexcept { return rtde_listener_.port(); }
  std::uint16_t script_port() const noexcept { return script_listener_.port(); }
  Impl(const RobotModel& model, const FakeUrParams& p)
      : p_(p),
        n_(model.dof()),
        q0_(p.q0.size() == n_ ? p.q0 : VecX::Zero(n_)),
        arm_(model, p.arm, kTick, q0_),
        rtde_listener_(p.rtde),
        script_listener_(p.script),
        lo_(model.lower_limits()),
        hi_(model.upper_limits()),
        vmax_(model.velocity_limits()),
        target_(q0_),
        follow_(q0_) {
    if (n_ != rtde::kJoints)
      throw std::invalid_argument("fake-ur: the robot has " + std::to_string(n_) +
                                  " joints; a UR arm has 6");
  }

  FakeUrReport run(const std::atomic<bool>* stop) {
    const auto start = Clock::now();
    start_ = start;
    const long ticks = static_cast<long>(std::ceil(p_.duration_s / kTick));
    for (long k = 0; k < ticks && !(stop != nullptr && stop->load()); ++k) {
      t_ = static_cast<double>(k) * kTick;
      accept_clients();
      read_client();
      faults();
      servo_program();
      move_arm();
      if (started_ && client_.open() && !stalled() && k % ticks_per_state_ == 0) send_state();
      const auto next = start + std::chrono::duration_cast<Clock::duration>(
                                    std::chrono::duration<double>((k + 1) * kTick));
      // Behind the controller clock (a loaded machine): counted, then caught up.
      const double behind = std::chrono::duration<double>(Clock::now() - next).count();
      report_.max_behind_s = std::max(report_.max_behind_s, behind);
      if (behind > kTick) ++report_.ticks_behind;
      std::this_thread::sleep_until(next);
    }
    report_.final_q = arm_.q();
    return report_;
  }

 private:
  bool stalled() const {
    return p_.stall_at_s >= 0.0 && t_ >= p_.stall_at_s && t_ < p_.stall_at_s + p_.stall_s;
  }
  bool protective() const {
    return p_.protective_stop_at_s >= 0.0 && t_ >= p_.protective_stop_at_s &&
           t_ < p_.protective_stop_at_s + p_.protective_stop_s;
  }
  double slider() const { return t_ >= p_.speed_scaling_at_s ? p_.speed_scaling : 1.0; }

  void accept_clients() {
    if (!client_.open()) {
      drivers::TcpStream s = rtde_listener_.accept(0.0);
      if (s.open()) {
        client_ = std::move(s);
        in_.clear();
        started_ = false;
        outputs_.clear();
        inputs_.clear();
        ++report_.connections;
      }
    }
    drivers::TcpStream script = script_listener_.accept(0.0);
    if (script.open()) take_script(script);
  }

  // The whole program (the sender closes), then "runs" it: the values of
  // its `global df_... = value` lines.
  void take_script(drivers::TcpStream& s) {
    std::string text;
    std::uint8_t buf[4096];
    const auto deadline = Clock::now() + std::chrono::milliseconds(200);
    while (Clock::now() < deadline && text.size() < (1u << 20)) {
      std::size_t n = 0;
      const drivers::TcpStream::Read r = s.read(buf, sizeof buf, &n, 0.05);
      if (r == drivers::TcpStream::Read::kData)
        text.append(reinterpret_cast<const char*>(buf), n);
      else if (r != drivers::TcpStream::Read::kNone)
        break;
    }
    ++report_.scripts_received;
    std::istringstream lines(text);
    std::string line;
    while (std::getline(lines, line)) {
      const auto g = line.find("global df_");
      const auto eq = line.find('=');
      if (g == std::string::npos || eq == std::string::npos) continue;
      std::string name = line.substr(g + 7, eq - g - 7);
      while (!name.empty() && name.back() == ' ') name.pop_back();
      const double value = std::strtod(line.c_str() + eq + 1, nullptr);
      if (name == "df_keepalive_register") keepalive_register_ = static_cast<int>(value);
      if (name == "df_first_double_register") first_double_ = static_cast<int>(value);
      if (name == "df_servo_t") servo_t_ = value;
      if (name == "df_keepalive_timeout_s") keepalive_timeout_s_ = value;
    }
    const bool registers_ok = keepalive_register_ >= 0 && keepalive_register_ < kRegisters &&
                              first_double_ >= 0 && first_double_ + rtde::kJoints <= kRegisters;
    if (protective() || !registers_ok) return;  // refused, as the controller refuses to play
    program_ = true;
    acting_ = false;
    silent_s_ = 0.0;
    last_counter_ = int_regs_[static_cast<std::size_t>(keepalive_register_)];
    out_int_[static_cast<std::size_t>(keepalive_register_)] = -1;
    target_ = follow_ = arm_.q();
    say("dangerfield: servo program started");
  }

  void read_client() {
    if (!client_.open()) return;
    std::size_t n = 0;
    for (;;) {
      const drivers::TcpStream::Read r = client_.read(in_.space(), in_.room(), &n, 0.0);
      if (r == drivers::TcpStream::Read::kData) {
        in_.commit(n);
        continue;
      }
      if (r != drivers::TcpStream::Read::kNone) {
        drop();
        return;
      }
      break;
    }
    rtde::Package pkg;
    for (;;) {
      const rtde::Stream::Next next = in_.next(pkg);
      if (next == rtde::Stream::Next::kNone) break;
      if (next == rtde::Stream::Next::kBroken) {
        drop();
        return;
      }
      handle(pkg);
    }
  }

  void reply(rtde::Type type, const std::uint8_t* payload, std::size_t size) {
    std::uint8_t buf[rtde::kMaxPackageBytes];
    const std::size_t n = rtde::write_package(type, payload, size, buf, sizeof buf);
    if (n == 0 || !client_.write_all(buf, n, 0.05)) drop();
  }
  void reply_byte(rtde::Type type, std::uint8_t b) { reply(type, &b, 1); }
  void say(std::string_view message) {
    std::uint8_t buf[rtde::kMaxPackageBytes];
    const std::size_t n = rtde::write_text_message(message, "fake-ur", 1, buf, sizeof buf);
    if (client_.open() && n > 0 && !client_.write_all(buf, n, 0.05)) drop();
  }

  void handle(const rtde::Package& pkg) {
    const std::string_view body(reinterpret_cast<const char*>(pkg.payload), pkg.size);
    switch (static_cast<rtde::Type>(pkg.type)) {
      case rtde::Type::kRequestProtocolVersion:
        reply_byte(rtde::Type::kRequestProtocolVersion,
                   pkg.size == 2 && rtde::read_u16(pkg.payload) == rtde::kProtocolVersion);
        return;
      case rtde::Type::kGetUrcontrolVersion: {
        std::uint8_t v[16];
        const std::uint32_t version[4] = {5, 15, 0, 0};
        for (int k = 0; k < 4; ++k) rtde::write_u32(v + 4 * k, version[k]);
        reply(rtde::Type::kGetUrcontrolVersion, v, sizeof v);
        return;
      }
      case rtde::Type::kSetupOutputs:
        if (pkg.size < 8) return drop();
        setup_outputs(rtde::read_double(pkg.payload), body.substr(8));
        return;
      case rtde::Type::kSetupInputs:
        setup_inputs(body);
        return;
      case rtde::Type::kStart:
        started_ = !outputs_.empty();
        reply_byte(rtde::Type::kStart, started_);
        return;
      case rtde::Type::kPause:
        started_ = false;
        reply_byte(rtde::Type::kPause, 1);
        return;
      case rtde::Type::kDataPackage:
        take_inputs(pkg);
        return;
      case rtde::Type::kTextMessage:
        return;
    }
  }

  void setup_outputs(double frequency, std::string_view names) {
    outputs_.clear();
    std::string types;
    bool ok = frequency >= 1.0 && frequency <= 500.0;
    for (const std::string& name : split(names)) {
      static const std::pair<const char*, std::pair<Field::Kind, const char*>> known[] = {
          {"timestamp", {Field::kTimestamp, "DOUBLE"}},
          {"actual_q", {Field::kActualQ, "VECTOR6D"}},
          {"actual_qd", {Field::kActualQd, "VECTOR6D"}},
          {"target_q", {Field::kTargetQ, "VECTOR6D"}},
          {"robot_mode", {Field::kRobotMode, "INT32"}},
          {"safety_mode", {Field::kSafetyMode, "INT32"}},
          {"runtime_state", {Field::kRuntimeState, "UINT32"}},
          {"speed_scaling", {Field::kSpeedScaling, "DOUBLE"}},
          {"actual_TCP_force", {Field::kTcpForce, "VECTOR6D"}}};
      const char* type = "NOT_FOUND";
      for (const auto& [n, kt] : known)
        if (name == n) {
          outputs_.push_back({kt.first, 0});
          type = kt.second;
        }
      if (const int r = register_number(name, "output_int_register_"); r >= 0) {
        outputs_.push_back({Field::kOutputInt, r});
        type = "INT32";
      }
      ok = ok && std::strcmp(type, "NOT_FOUND") != 0;
      types += (types.empty() ? "" : ",") + std::string(type);
    }
    if (!ok) outputs_.clear();
    ticks_per_state_ = ok ? std::max(1L, std::lround(500.0 / frequency)) : 1;
    std::vector<std::uint8_t> payload(1 + types.size());
    payload[0] = ok ? 1 : 0;
    std::memcpy(payload.data() + 1, types.data(), types.size());
    reply(rtde::Type::kSetupOutputs, payload.data(), payload.size());
  }

  void setup_inputs(std::string_view names) {
    inputs_.clear();
    std::string types;
    bool ok = true;
    for (const std::string& name : split(names)) {
      std::string type = "NOT_FOUND";
      const int i = register_number(name, "input_int_register_");
      const int d = register_number(name, "input_double_register_");
      if (i >= 0 || d >= 0) {
        const int r = i >= 0 ? i : d;
        type = r < p_.registers_in_use_below ? "IN_USE" : (i >= 0 ? "INT32" : "DOUBLE");
        inputs_.push_back({i >= 0 ? Field::kInputInt : Field::kInputDouble, r});
      }
      ok = ok && (type == "INT32" || type == "DOUBLE");
      types += (types.empty() ? "" : ",") + type;
    }
    if (!ok) inputs_.clear();
    std::vector<std::uint8_t> payload(1 + types.size());
    payload[0] = ok ? 2 : 0;
    std::memcpy(payload.data() + 1, types.data(), types.size());
    reply(rtde::Type::kSetupInputs, payload.data(), payload.size());
  }

  void take_inputs(const rtde::Package& pkg) {
    std::size_t need = 1;
    for (const Field& f : inputs_) need += f.kind == Field::kInputInt ? 4 : 8;
    if (inputs_.empty() || pkg.size != need || pkg.payload[0] != 2) {
      ++report_.malformed_inputs;
      return;
    }
    const std::uint8_t* in = pkg.payload + 1;
    for (const Field& f : inputs_) {
      if (f.kind == Field::kInputInt) {
        int_regs_[static_cast<std::size_t>(f.index)] =
            static_cast<std::int32_t>(rtde::read_u32(in));
        in += 4;
      } else {
        double_regs_[static_cast<std::size_t>(f.index)] = rtde::read_double(in);
        in += 8;
      }
    }
    ++report_.inputs_received;
  }

  void send_state() {
    std::vector<std::uint8_t> p{1};
    const auto put6 = [&](const VecX& v) {
      for (int k = 0; k < rtde::kJoints; ++k) {
        std::uint8_t b[8];
        rtde::write_double(b, v[k]);
        p.insert(p.end(), b, b + 8);
      }
    };
    const auto put32 = [&](std::uint32_t v) {
      std::uint8_t b[4];
      rtde::write_u32(b, v);
      p.insert(p.end(), b, b + 4);
    };
    const auto putd = [&](double v) {
      std::uint8_t b[8];
      rtde::write_double(b, v);
      p.insert(p.end(), b, b + 8);
    };
    for (const Field& f : outputs_) {
      switch (f.kind) {
        case Field::kTimestamp:
          // When measured: now (a loaded machine delays the fake's ticks,
          // a controller's never; the stamp keeps the delivery's delay apart).
          putd(std::max(t_, std::chrono::duration<double>(Clock::now() - start_).count()));
          break;
        case Field::kActualQ:
          put6(arm_.q());
          break;
        case Field::kActualQd:
          put6(arm_.qd());
          break;
        case Field::kTargetQ:
          put6(follow_);
          break;
        case Field::kRobotMode:
          put32(rtde::kRobotModeRunning);
          break;
        case Field::kSafetyMode:
          put32(protective() ? rtde::kSafetyProtectiveStop : rtde::kSafetyNormal);
          break;
        case Field::kRuntimeState:
          put32(program_ ? rtde::kRuntimePlaying : rtde::kRuntimeStopped);
          break;
        case Field::kSpeedScaling:
          putd(slider());
          break;
        case Field::kTcpForce:
          put6(VecX::Zero(rtde::kJoints));
          break;
        case Field::kOutputInt:
          put32(static_cast<std::uint32_t>(out_int_[static_cast<std::size_t>(f.index)]));
          break;
        default:
          break;
      }
    }
    reply(rtde::Type::kDataPackage, p.data(), p.size());
    if (client_.open()) ++report_.states_sent;
  }

  void faults() {
    const auto at = [&](double when) { return when >= 0.0 && t_ >= when && t_ < when + kTick; };
    if (at(p_.drop_at_s) && client_.open()) drop();
    if (at(p_.garbage_at_s) && client_.open()) {
      const std::uint8_t garbage[] = {0xff, 0xff, 'U', 1, 2, 3};
      (void)client_.write_all(garbage, sizeof garbage, 0.05);
    }
    if (at(p_.protective_stop_at_s)) {
      ++report_.protective_stops;
      program_ = false;  // a protective stop ends the program
      say("protective stop");
    }
  }

  // dangerfield_servo.script, as the controller runs it each cycle.
  void servo_program() {
    if (!program_) return;
    const std::int32_t counter = int_regs_[static_cast<std::size_t>(keepalive_register_)];
    if (counter != last_counter_) {
      // The cell's cycles since the last target (its keep-alive counts them).
      const double cycles = static_cast<double>(static_cast<std::uint32_t>(counter) -
                                                static_cast<std::uint32_t>(last_counter_));
      last_counter_ = counter;
      silent_s_ = 0.0;
      const VecX before = target_;
      for (int k = 0; k < rtde::kJoints; ++k)
        target_[k] = double_regs_[static_cast<std::size_t>(first_double_ + k)];
      out_int_[static_cast<std::size_t>(keepalive_register_)] = counter;
      for (int k = 0; k < n_; ++k) {
        if (target_[k] < lo_[k] || target_[k] > hi_[k]) ++report_.limit_violations;
        // A jump: a step beyond the speed limit over the time since the last
        // target, or over the cell's cycles since it where that is longer (a
        // fake behind its clock reads two of them in one tick; a controller
        // never falls behind).
        if (acting_)
          report_.max_speed_ratio = std::max(
              report_.max_speed_ratio,
              std::abs(target_[k] - before[k]) /
                  (vmax_[k] * std::max({servo_t_, t_ - last_target_t_, cycles * servo_t_})));
      }
      acting_ = true;
      last_target_t_ = t_;
    } else if (acting_) {
      silent_s_ += kTick;
    }
    if (acting_ && silent_s_ > keepalive_timeout_s_) {
      ++report_.keepalive_stops;
      say("dangerfield: keep-alive lost, stopping");
      program_ =
          false;  // stopj, halt: modelled as the servo held where the arm is (its lag brakes it)
    }
  }

  // servoj: the target followed at most at the slider's share of the speed
  // limits; stopped (no program, a protective stop): the arm brakes and holds.
  void move_arm() {
    const bool servo = program_ && acting_ && !protective();
    if (servo) {
      const double share = std::max(slider(), 0.0);
      for (int k = 0; k < n_; ++k) {
        const double step = share * vmax_[k] * kTick;
        const double d = target_[k] - follow_[k];
        follow_[k] += std::clamp(d, -step, step);
      }
    } else {
      if ((arm_.qd().cwiseAbs().array() > 1e-3).any() && stopped_ticks_ > 250)
        ++report_.moved_while_stopped;
      follow_ = arm_.q();
    }
    stopped_ticks_ = servo ? 0 : stopped_ticks_ + 1;
    arm_.step(follow_);
  }

  void drop() {
    client_.close();
    in_.clear();
    started_ = false;
  }

  const FakeUrParams p_;
  const int n_;
  const VecX q0_;
  sim::SimulatedArm arm_;
  drivers::TcpListener rtde_listener_, script_listener_;
  drivers::TcpStream client_;
  rtde::Stream in_;
  const VecX lo_, hi_, vmax_;
  FakeUrReport report_;
  double t_ = 0.0;
  Clock::time_point start_;
  bool started_ = false;
  std::vector<Field> outputs_, inputs_;
  long ticks_per_state_ = 1;
  std::array<std::int32_t, kRegisters> int_regs_{}, out_int_{};
  std::array<double, kRegisters> double_regs_{};
  // The servo program's state and parameters.
  bool program_ = false, acting_ = false;
  int keepalive_register_ = 24, first_double_ = 24;
  double servo_t_ = 0.002, keepalive_timeout_s_ = 0.1;
  double silent_s_ = 0.0, last_target_t_ = 0.0;
  std::int32_t last_counter_ = 0;
  VecX target_, follow_;
  long stopped_ticks_ = 0;
};

FakeUrController::FakeUrController(const RobotModel& model, const FakeUrParams& params)
    : impl_(std::make_unique<Impl>(model, params)) {}
FakeUrController::~FakeUrController() = default;
std::uint16_t FakeUrController::rtde_port() const noexcept { return impl_->rtde_port(); }
std::uint16_t FakeUrController::script_port() const noexcept { return impl_->script_port(); }
FakeUrReport FakeUrController::run(const std::atomic<bool>* stop) { return impl_->run(stop); }

FakeUrReport run_fake_ur(const RobotModel& model, const FakeUrParams& p,
                         const std::atomic<bool>* stop) {
  return FakeUrController(model, p).run(stop);
}

}  // namespace dangerfield::peers
