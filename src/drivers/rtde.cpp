// RTDE v2 (UR's "Real-Time Data Exchange (RTDE) Guide"): the codec and the
// client's negotiation and data stream.
#include "dangerfield/drivers/rtde.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>

namespace dangerfield::drivers {
namespace rtde {

bool is_known_type(std::uint8_t t) noexcept {
  switch (static_cast<Type>(t)) {
    case Type::kRequestProtocolVersion:
    case Type::kGetUrcontrolVersion:
    case Type::kTextMessage:
    case Type::kDataPackage:
    case Type::kSetupOutputs:
    case Type::kSetupInputs:
    case Type::kStart:
    case Type::kPause:
      return true;
  }
  return false;
}

std::string output_names(int echo_register) {
  return "timestamp,actual_q,actual_qd,target_q,robot_mode,safety_mode,runtime_state,"
         "speed_scaling,actual_TCP_force,output_int_register_" +
         std::to_string(echo_register);
}

std::string input_names(int keepalive_register, int first_double_register) {
  std::string s = "input_int_register_" + std::to_string(keepalive_register);
  for (int k = 0; k < kJoints; ++k)
    s += ",input_double_register_" + std::to_string(first_double_register + k);
  return s;
}

std::size_t write_u16(std::uint8_t* out, std::uint16_t v) noexcept {
  out[0] = static_cast<std::uint8_t>(v >> 8);
  out[1] = static_cast<std::uint8_t>(v);
  return 2;
}

std::size_t write_u32(std::uint8_t* out, std::uint32_t v) noexcept {
  for (int k = 0; k < 4; ++k) out[k] = static_cast<std::uint8_t>(v >> (24 - 8 * k));
  return 4;
}

std::size_t write_double(std::uint8_t* out, double v) noexcept {
  std::uint64_t bits = 0;
  std::memcpy(&bits, &v, 8);
  for (int k = 0; k < 8; ++k) out[k] = static_cast<std::uint8_t>(bits >> (56 - 8 * k));
  return 8;
}

std::uint16_t read_u16(const std::uint8_t* in) noexcept {
  return static_cast<std::uint16_t>((in[0] << 8) | in[1]);
}

std::uint32_t read_u32(const std::uint8_t* in) noexcept {
  std::uint32_t v = 0;
  for (int k = 0; k < 4; ++k) v = (v << 8) | in[k];
  return v;
}

double read_double(const std::uint8_t* in) noexcept {
  std::uint64_t bits = 0;
  for (int k = 0; k < 8; ++k) bits = (bits << 8) | in[k];
  double v = 0.0;
  std::memcpy(&v, &bits, 8);
  return v;
}

std::size_t write_package(Type type, const std::uint8_t* payload, std::size_t size,
                          std::uint8_t* out, std::size_t capacity) noexcept {
  const std::size_t total = kHeaderBytes + size;
  if (total > capacity || total > kMaxPackageBytes) return 0;
  write_u16(out, static_cast<std::uint16_t>(total));
  out[2] = static_cast<std::uint8_t>(type);
  if (size > 0) std::memmove(out + kHeaderBytes, payload, size);
  return total;
}

std::size_t write_package(Type type, std::string_view text, std::uint8_t* out,
                          std::size_t capacity) noexcept {
  return write_package(type, reinterpret_cast<const std::uint8_t*>(text.data()), text.size(), out,
                       capacity);
}

std::size_t write_inputs(std::uint8_t recipe_id, std::int32_t keepalive, const double* q,
                         std::uint8_t* out, std::size_t capacity) noexcept {
  std::uint8_t p[kInputsPayloadBytes];
  std::size_t n = 0;
  p[n++] = recipe_id;
  n += write_u32(p + n, static_cast<std::uint32_t>(keepalive));
  for (int k = 0; k < kJoints; ++k) n += write_double(p + n, q[k]);
  return write_package(Type::kDataPackage, p, n, out, capacity);
}

std::size_t write_state(std::uint8_t recipe_id, const State& s, std::uint8_t* out,
                        std::size_t capacity) noexcept {
  std::uint8_t p[kStatePayloadBytes];
  std::size_t n = 0;
  p[n++] = recipe_id;
  n += write_double(p + n, s.timestamp_s);
  for (const auto* v : {&s.actual_q, &s.actual_qd, &s.target_q})
    for (double x : *v) n += write_double(p + n, x);
  n += write_u32(p + n, static_cast<std::uint32_t>(s.robot_mode));
  n += write_u32(p + n, static_cast<std::uint32_t>(s.safety_mode));
  n += write_u32(p + n, s.runtime_state);
  n += write_double(p + n, s.speed_scaling);
  for (double x : s.tcp_force) n += write_double(p + n, x);
  n += write_u32(p + n, static_cast<std::uint32_t>(s.keepalive_echo));
  return write_package(Type::kDataPackage, p, n, out, capacity);
}

Parse parse_state(const Package& p, std::uint8_t recipe_id, State& out) noexcept {
  if (p.size != kStatePayloadBytes) return Parse::kWrongSize;
  if (p.payload[0] != recipe_id) return Parse::kWrongRecipe;
  const std::uint8_t* in = p.payload + 1;
  State s;
  s.timestamp_s = read_double(in);
  in += 8;
  bool finite = std::isfinite(s.timestamp_s);
  for (auto* v : {&s.actual_q, &s.actual_qd, &s.target_q})
    for (double& x : *v) {
      x = read_double(in);
      in += 8;
      finite = finite && std::isfinite(x);
    }
  s.robot_mode = static_cast<std::int32_t>(read_u32(in));
  s.safety_mode = static_cast<std::int32_t>(read_u32(in + 4));
  s.runtime_state = read_u32(in + 8);
  s.speed_scaling = read_double(in + 12);
  in += 20;
  finite = finite && std::isfinite(s.speed_scaling);
  for (double& x : s.tcp_force) {
    x = read_double(in);
    in += 8;
    finite = finite && std::isfinite(x);
  }
  s.keepalive_echo = static_cast<std::int32_t>(read_u32(in));
  if (!finite) return Parse::kNotFinite;
  out = s;
  return Parse::kOk;
}

Parse parse_inputs(const Package& p, std::uint8_t recipe_id, std::int32_t* keepalive,
                   double* q) noexcept {
  if (p.size != kInputsPayloadBytes) return Parse::kWrongSize;
  if (p.payload[0] != recipe_id) return Parse::kWrongRecipe;
  double v[kJoints];
  bool finite = true;
  for (int k = 0; k < kJoints; ++k) {
    v[k] = read_double(p.payload + 5 + 8 * k);
    finite = finite && std::isfinite(v[k]);
  }
  if (!finite) return Parse::kNotFinite;
  *keepalive = static_cast<std::int32_t>(read_u32(p.payload + 1));
  std::copy(v, v + kJoints, q);
  return Parse::kOk;
}

bool parse_setup_reply(const Package& p, std::uint8_t* recipe_id,
                       std::string_view* types) noexcept {
  if (p.size < 1) return false;
  *recipe_id = p.payload[0];
  *types = std::string_view(reinterpret_cast<const char*>(p.payload + 1), p.size - 1);
  return true;
}

bool parse_text_message(const Package& p, std::string_view* message, std::string_view* source,
                        std::uint8_t* level) noexcept {
  const auto* c = reinterpret_cast<const char*>(p.payload);
  std::size_t at = 0;
  if (p.size < at + 1) return false;
  const std::size_t m = p.payload[at++];
  if (p.size < at + m + 1) return false;
  *message = std::string_view(c + at, m);
  at += m;
  const std::size_t s = p.payload[at++];
  if (p.size != at + s + 1) return false;
  *source = std::string_view(c + at, s);
  *level = p.payload[at + s];
  return true;
}

std::size_t write_text_message(std::string_view message, std::string_view source,
                               std::uint8_t level, std::uint8_t* out,
                               std::size_t capacity) noexcept {
  std::uint8_t p[3 + 2 * 255];
  const std::size_t m = std::min<std::size_t>(message.size(), 255),
                    s = std::min<std::size_t>(source.size(), 255);
  std::size_t n = 0;
  p[n++] = static_cast<std::uint8_t>(m);
  std::copy_n(message.data(), m, p + n);  // an empty view's data() may be null
  n += m;
  p[n++] = static_cast<std::uint8_t>(s);
  std::copy_n(source.data(), s, p + n);
  n += s;
  p[n++] = level;
  return write_package(Type::kTextMessage, p, n, out, capacity);
}

Stream::Next Stream::next(Package& out) noexcept {
  const std::size_t size =
      end_ - begin_ >= kHeaderBytes ? read_u16(buf_.data() + begin_) : kHeaderBytes;
  if (size < kHeaderBytes || size > kMaxPackageBytes) return Next::kBroken;
  if (end_ - begin_ < size) {
    // Not whole yet: keep room by moving the partial package to the front.
    if (begin_ > 0) {
      std::memmove(buf_.data(), buf_.data() + begin_, end_ - begin_);
      end_ -= begin_;
      begin_ = 0;
    }
    return Next::kNone;
  }
  out.type = buf_[begin_ + 2];
  out.payload = buf_.data() + begin_ + kHeaderBytes;
  out.size = size - kHeaderBytes;
  begin_ += size;
  return Next::kPackage;
}

}  // namespace rtde

const char* to_string(RtdeConnect r) noexcept {
  switch (r) {
    case RtdeConnect::kOk:
      return "connected";
    case RtdeConnect::kRefused:
      return "cannot connect to the RTDE port (is the controller on, and its address right?)";
    case RtdeConnect::kNoReply:
      return "no reply in time during the negotiation";
    case RtdeConnect::kVersionRefused:
      return "the controller refused RTDE protocol version 2 (PolyScope 3.10 / 5.4 or later "
             "needed)";
    case RtdeConnect::kOutputsRefused:
      return "the controller refused the output recipe";
    case RtdeConnect::kInputsInUse:
      return "the input registers are in use by another RTDE client (or a fieldbus): choose "
             "other registers, or stop the other client";
    case RtdeConnect::kInputsRefused:
      return "the controller refused the input recipe";
    case RtdeConnect::kScriptNotSent:
      return "the script port did not take the servo program";
    case RtdeConnect::kStartRefused:
      return "the controller refused to start the synchronisation";
    case RtdeConnect::kBroken:
      return "the stream broke during the negotiation (framing lost)";
  }
  return "unknown";
}

RtdeClient::RtdeClient(RtdeClientParams params)
    : params_(std::move(params)),
      outputs_(rtde::output_names(params_.keepalive_register)),
      inputs_(rtde::input_names(params_.keepalive_register, params_.first_double_register)),
      controller_(to_sockaddr(params_.controller)),
      script_(to_sockaddr({params_.controller.address, params_.script_port})) {}

void RtdeClient::close_stream() noexcept {
  stream_.close();
  in_.clear();
  started_ = false;
}

RtdeConnect RtdeClient::fail(RtdeConnect r, std::string_view detail) noexcept {
  ++counters_.connect_failures;
  const std::size_t n = std::min(detail.size(), detail_.size() - 1);
  std::copy_n(detail.data(), n, detail_.data());  // an empty view's data() may be null
  detail_[n] = '\0';
  close_stream();
  return r;
}

void RtdeClient::disconnect() noexcept {
  if (stream_.open()) {
    (void)send_package(rtde::Type::kPause, nullptr, 0);
    ++counters_.disconnects;
  }
  close_stream();
}

bool RtdeClient::send_package(rtde::Type type, const std::uint8_t* payload,
                              std::size_t size) noexcept {
  const std::size_t n = rtde::write_package(type, payload, size, out_.data(), out_.size());
  return n > 0 && stream_.write_all(out_.data(), n, params_.connect_timeout_s);
}

bool RtdeClient::send_text(rtde::Type type, std::string_view text) noexcept {
  return send_package(type, reinterpret_cast<const std::uint8_t*>(text.data()), text.size());
}

void RtdeClient::take_text(const rtde::Package& p) noexcept {
  ++counters_.text_messages;
  std::string_view message, source;
  std::uint8_t level = 0;
  if (!rtde::parse_text_message(p, &message, &source, &level)) return;
  const std::size_t s = std::min(source.size(), std::size_t{40});
  const std::size_t m = std::min(message.size(), text_.size() - s - 3);
  std::copy_n(source.data(), s, text_.data());
  text_[s] = ':';
  text_[s + 1] = ' ';
  std::copy_n(message.data(), m, text_.data() + s + 2);
  text_[s + 2 + m] = '\0';
}

bool RtdeClient::await(rtde::Type type, rtde::Package& out) noexcept {
  const auto deadline =
      std::chrono::steady_clock::now() + std::chrono::duration<double>(params_.connect_timeout_s);
  for (;;) {
    for (;;) {
      const rtde::Stream::Next next = in_.next(out);
      if (next == rtde::Stream::Next::kBroken) return false;
      if (next == rtde::Stream::Next::kNone) break;
      ++counters_.packages;
      if (out.type == static_cast<std::uint8_t>(type)) return true;
      if (out.type == static_cast<std::uint8_t>(rtde::Type::kTextMessage)) take_text(out);
      // Anything else before the reply (an old data package) is skipped.
    }
    const double left =
        std::chrono::duration<double>(deadline - std::chrono::steady_clock::now()).count();
    if (left <= 0.0 || in_.room() == 0) return false;
    std::size_t n = 0;
    if (stream_.read(in_.space(), in_.room(), &n, left) != TcpStream::Read::kData) {
      if (!stream_.open()) return false;
      if (std::chrono::steady_clock::now() >= deadline) return false;
      continue;
    }
    in_.commit(n);
  }
}

RtdeConnect RtdeClient::connect() noexcept {
  disconnect();
  last_timestamp_ = -1.0;
  if (!stream_.connect(controller_, params_.connect_timeout_s)) return fail(RtdeConnect::kRefused);
  rtde::Package p;
  // 1. Protocol version 2.
  std::uint8_t payload[8 + rtde::kMaxPackageBytes];
  (void)rtde::write_u16(payload, rtde::kProtocolVersion);
  if (!send_package(rtde::Type::kRequestProtocolVersion, payload, 2) ||
      !await(rtde::Type::kRequestProtocolVersion, p))
    return fail(RtdeConnect::kNoReply, "protocol version");
  if (p.size != 1 || p.payload[0] != 1) return fail(RtdeConnect::kVersionRefused);
  // 2. The controller's version (for the log).
  if (!send_package(rtde::Type::kGetUrcontrolVersion, nullptr, 0) ||
      !await(rtde::Type::kGetUrcontrolVersion, p))
    return fail(RtdeConnect::kNoReply, "controller version");
  if (p.size == 16)
    for (int k = 0; k < 4; ++k)
      version_[static_cast<std::size_t>(k)] = rtde::read_u32(p.payload + 4 * k);
  // 3. The outputs at the frequency.
  std::size_t n = rtde::write_double(payload, params_.frequency_hz);
  std::memcpy(payload + n, outputs_.data(), outputs_.size());
  n += outputs_.size();
  std::string_view types;
  if (!send_package(rtde::Type::kSetupOutputs, payload, n) || !await(rtde::Type::kSetupOutputs, p))
    return fail(RtdeConnect::kNoReply, "output recipe");
  if (!rtde::parse_setup_reply(p, &output_recipe_, &types) || types != rtde::kOutputTypes ||
      output_recipe_ == 0)
    return fail(RtdeConnect::kOutputsRefused, types);
  // 4. The inputs.
  if (!send_text(rtde::Type::kSetupInputs, inputs_) || !await(rtde::Type::kSetupInputs, p))
    return fail(RtdeConnect::kNoReply, "input recipe");
  if (!rtde::parse_setup_reply(p, &input_recipe_, &types)) return fail(RtdeConnect::kInputsRefused);
  if (types.find("IN_USE") != std::string_view::npos) return fail(RtdeConnect::kInputsInUse, types);
  if (types != rtde::kInputTypes || input_recipe_ == 0)
    return fail(RtdeConnect::kInputsRefused, types);
  // 5. The servo program, then the synchronisation.
  if (!send_script()) return fail(RtdeConnect::kScriptNotSent);
  if (!send_package(rtde::Type::kStart, nullptr, 0) || !await(rtde::Type::kStart, p))
    return fail(RtdeConnect::kNoReply, "start");
  if (p.size != 1 || p.payload[0] != 1) return fail(RtdeConnect::kStartRefused);
  started_ = true;
  ++counters_.connections;
  detail_[0] = '\0';
  return RtdeConnect::kOk;
}

bool RtdeClient::send_script() noexcept {
  if (params_.script.empty()) return true;
  TcpStream s;
  if (!s.connect(script_, params_.connect_timeout_s)) return false;
  const bool ok = s.write_all(reinterpret_cast<const std::uint8_t*>(params_.script.data()),
                              params_.script.size(), params_.connect_timeout_s);
  if (ok) ++counters_.scripts_sent;
  return ok;
}

bool RtdeClient::poll(rtde::State& out, double timeout_s) noexcept {
  if (!connected()) return false;
  bool fresh = false;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  for (;;) {
    std::size_t n = 0;
    const double wait =
        fresh ? 0.0
              : std::chrono::duration<double>(deadline - std::chrono::steady_clock::now()).count();
    const TcpStream::Read r =
        in_.room() > 0 ? stream_.read(in_.space(), in_.room(), &n, wait) : TcpStream::Read::kNone;
    if (r == TcpStream::Read::kClosed || r == TcpStream::Read::kError) {
      ++counters_.disconnects;
      close_stream();
      return fresh;
    }
    if (r == TcpStream::Read::kData) in_.commit(n);
    rtde::Package p;
    for (;;) {
      const rtde::Stream::Next next = in_.next(p);
      if (next == rtde::Stream::Next::kNone) break;
      if (next == rtde::Stream::Next::kBroken) {
        ++counters_.oversized;
        ++counters_.disconnects;
        close_stream();
        return fresh;
      }
      ++counters_.packages;
      if (!rtde::is_known_type(p.type)) {
        ++counters_.unknown_type;
        continue;
      }
      if (p.type == static_cast<std::uint8_t>(rtde::Type::kTextMessage)) {
        take_text(p);
        continue;
      }
      if (p.type != static_cast<std::uint8_t>(rtde::Type::kDataPackage)) continue;
      rtde::State s;
      if (rtde::parse_state(p, output_recipe_, s) != rtde::Parse::kOk) {
        ++counters_.malformed;
        continue;
      }
      if (!(s.timestamp_s > last_timestamp_)) {
        ++counters_.out_of_order;
        continue;
      }
      last_timestamp_ = s.timestamp_s;
      ++counters_.states;
      if (fresh) ++counters_.superseded;
      out = s;
      fresh = true;
    }
    // Drain what else is waiting, then answer the newest.
    if (r != TcpStream::Read::kData) return fresh;
  }
}

bool RtdeClient::send_inputs(std::int32_t keepalive, const double* q_rad) noexcept {
  if (!connected()) return false;
  const std::size_t n =
      rtde::write_inputs(input_recipe_, keepalive, q_rad, out_.data(), out_.size());
  if (n > 0 && stream_.write_all(out_.data(), n, 0.001)) {
    ++counters_.inputs_sent;
    return true;
  }
  ++counters_.send_errors;
  return false;
}

}  // namespace dangerfield::drivers
