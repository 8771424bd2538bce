// Universal Robots' Real-Time Data Exchange (RTDE), protocol version 2, as
// UR's "Real-Time Data Exchange (RTDE) Guide" describes it (docs/drivers.md):
// packages of a big-endian header (uint16 size including the header, uint8
// type) and a payload; the client negotiates the version, sets up an output
// recipe (the robot's state at a frequency) and an input recipe (registers
// it writes), then starts the synchronisation. The codec is pure (no I/O) and
// real-time safe; RtdeClient is the TCP side.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include "dangerfield/drivers/tcp.hpp"

namespace dangerfield::drivers {

namespace rtde {

constexpr std::uint16_t kProtocolVersion = 2;
constexpr std::size_t kHeaderBytes = 3;
/// The largest package either side accepts: a text message of two 255-byte
/// strings, a setup of our recipes and a data package all fit.
constexpr std::size_t kMaxPackageBytes = 1024;
constexpr int kJoints = 6;
constexpr double kControllerPeriodS = 0.002;  ///< e-Series: 500 Hz.

enum class Type : std::uint8_t {
  kRequestProtocolVersion = 'V',
  kGetUrcontrolVersion = 'v',
  kTextMessage = 'M',
  kDataPackage = 'U',
  kSetupOutputs = 'O',
  kSetupInputs = 'I',
  kStart = 'S',
  kPause = 'P',
};
bool is_known_type(std::uint8_t type) noexcept;

// The guide's values of robot_mode, safety_mode and runtime_state that the
// driver acts on.
constexpr int kRobotModeRunning = 7;
constexpr int kSafetyNormal = 1, kSafetyReduced = 2, kSafetyProtectiveStop = 3;
constexpr std::uint32_t kRuntimePlaying = 2, kRuntimeStopped = 1;

/// The robot's state in our output recipe (output_names()' order).
struct State {
  double timestamp_s = 0.0;  ///< The controller's time since it started (s).
  std::array<double, kJoints> actual_q{}, actual_qd{}, target_q{};
  std::int32_t robot_mode = 0, safety_mode = 0;
  std::uint32_t runtime_state = 0;
  double speed_scaling = 1.0;  ///< The teach pendant's slider times any trajectory scaling, [0, 1].
  std::array<double, kJoints> tcp_force{};  ///< actual_TCP_force (N, N m).
  /// The servo program's echo of the last keep-alive it acted on (-1: none yet).
  std::int32_t keepalive_echo = -1;
};

/// The output recipe's variables for the echo register `echo_register`
/// (output_int_register_N), comma-separated as the setup sends them, and the
/// types the controller must answer.
std::string output_names(int echo_register);
constexpr std::string_view kOutputTypes =
    "DOUBLE,VECTOR6D,VECTOR6D,VECTOR6D,INT32,INT32,UINT32,DOUBLE,VECTOR6D,INT32";
/// The input recipe: the keep-alive int register, then six double registers.
std::string input_names(int keepalive_register, int first_double_register);
constexpr std::string_view kInputTypes = "INT32,DOUBLE,DOUBLE,DOUBLE,DOUBLE,DOUBLE,DOUBLE";
/// Payload bytes of a data package of each recipe (the recipe id included).
constexpr std::size_t kStatePayloadBytes = 1 + 8 + 3 * 48 + 4 + 4 + 4 + 8 + 48 + 4;
constexpr std::size_t kInputsPayloadBytes = 1 + 4 + 6 * 8;

/// A package in a buffer: its type and payload.
struct Package {
  std::uint8_t type = 0;
  const std::uint8_t* payload = nullptr;
  std::size_t size = 0;  ///< Payload bytes.
};

/// Writes a package of `type` with `payload` into out; its size (0 if it
/// does not fit or exceeds kMaxPackageBytes). Real-time safe.
std::size_t write_package(Type type, const std::uint8_t* payload, std::size_t size,
                          std::uint8_t* out, std::size_t capacity) noexcept;
/// The same with a text payload (setup requests' variable names).
std::size_t write_package(Type type, std::string_view text, std::uint8_t* out,
                          std::size_t capacity) noexcept;

// Payload writers and readers (big-endian). Real-time safe.
std::size_t write_u16(std::uint8_t* out, std::uint16_t v) noexcept;
std::size_t write_u32(std::uint8_t* out, std::uint32_t v) noexcept;
std::size_t write_double(std::uint8_t* out, double v) noexcept;
std::uint16_t read_u16(const std::uint8_t* in) noexcept;
std::uint32_t read_u32(const std::uint8_t* in) noexcept;
double read_double(const std::uint8_t* in) noexcept;

/// Our inputs' data package (recipe `recipe_id`): keep-alive, six joints (rad).
std::size_t write_inputs(std::uint8_t recipe_id, std::int32_t keepalive, const double* q_rad,
                         std::uint8_t* out, std::size_t capacity) noexcept;
/// A state's data package (the fake controller's side).
std::size_t write_state(std::uint8_t recipe_id, const State& s, std::uint8_t* out,
                        std::size_t capacity) noexcept;

enum class Parse { kOk, kWrongSize, kWrongRecipe, kNotFinite };
/// A data package of our output recipe; kNotFinite if a value is NaN/Inf.
Parse parse_state(const Package& p, std::uint8_t recipe_id, State& out) noexcept;
/// A data package of our input recipe (the fake controller's side).
Parse parse_inputs(const Package& p, std::uint8_t recipe_id, std::int32_t* keepalive,
                   double* q_rad) noexcept;
/// A setup reply: the recipe id and the types (views into the payload).
bool parse_setup_reply(const Package& p, std::uint8_t* recipe_id, std::string_view* types) noexcept;
/// A text message (v2: message, source, warning level).
bool parse_text_message(const Package& p, std::string_view* message, std::string_view* source,
                        std::uint8_t* level) noexcept;
std::size_t write_text_message(std::string_view message, std::string_view source,
                               std::uint8_t level, std::uint8_t* out,
                               std::size_t capacity) noexcept;

/// Splits a TCP byte stream into packages. A header that cannot be (size <
/// 3 or > kMaxPackageBytes) loses the framing: the stream must be dropped.
class Stream {
 public:
  enum class Next { kNone, kPackage, kBroken };
  /// Where to read into, and how much room there is.
  std::uint8_t* space() noexcept { return buf_.data() + end_; }
  std::size_t room() const noexcept { return buf_.size() - end_; }
  void commit(std::size_t n) noexcept { end_ += n; }
  /// The next whole package (valid until the next call). Real-time safe.
  Next next(Package& out) noexcept;
  void clear() noexcept { begin_ = end_ = 0; }

 private:
  std::array<std::uint8_t, 4 * kMaxPackageBytes> buf_{};
  std::size_t begin_ = 0, end_ = 0;
};

}  // namespace rtde

struct RtdeClientParams {
  UdpEndpoint controller{"127.0.0.1", 30004};  ///< The RTDE server.
  std::uint16_t script_port = 30002;           ///< Where the servo program is sent.
  double frequency_hz = 500.0;                 ///< The output recipe's rate.
  int keepalive_register = 24;     ///< input_int_register_N (and output_int_register_N: the echo).
  int first_double_register = 24;  ///< input_double_register_N .. N+5: the joint targets.
  std::string script;              ///< The servo program's text, sent on every (re)connection.
  double connect_timeout_s = 0.5;  ///< Each step of the negotiation.
};

/// What a connection attempt ended in.
enum class RtdeConnect {
  kOk,
  kRefused,         ///< TCP connect failed (no controller, wrong address).
  kNoReply,         ///< A negotiation step got no answer in time.
  kVersionRefused,  ///< The controller does not speak protocol version 2.
  kOutputsRefused,  ///< The output recipe: a variable NOT_FOUND or of another type.
  kInputsInUse,     ///< The input registers are held by another RTDE client.
  kInputsRefused,   ///< The input recipe: a variable NOT_FOUND or of another type.
  kScriptNotSent,   ///< The script port did not take the program.
  kStartRefused,    ///< The controller refused to start the synchronisation.
  kBroken,          ///< The stream broke (framing, oversized) during the negotiation.
};
const char* to_string(RtdeConnect r) noexcept;

struct RtdeCounters {
  long connections = 0;  ///< Negotiations that reached the data stream.
  long connect_failures = 0;
  long disconnects = 0;    ///< The stream closed, broke or went silent.
  long packages = 0;       ///< Whole packages read.
  long states = 0;         ///< Data packages of our recipe accepted.
  long superseded = 0;     ///< States a newer one replaced before the loop read it.
  long malformed = 0;      ///< Data packages of the wrong size, recipe or non-finite.
  long out_of_order = 0;   ///< States not newer than the last (timestamp): dropped.
  long unknown_type = 0;   ///< Packages of a type the guide does not define: skipped.
  long oversized = 0;      ///< Headers beyond kMaxPackageBytes (or below 3): stream dropped.
  long text_messages = 0;  ///< The controller's messages (logged).
  long inputs_sent = 0;
  long send_errors = 0;
  long scripts_sent = 0;
};

/// The TCP client. connect() negotiates (blocking, bounded); poll() and
/// send_inputs() are real-time safe and never block beyond their timeout.
class RtdeClient {
 public:
  /// Setup: builds the recipes; connects nowhere yet.
  explicit RtdeClient(RtdeClientParams params);
  /// Negotiates version 2, reads the controller's version, sets up both
  /// recipes, sends the servo program and starts. On failure the stream is
  /// closed and `detail` says which (a variable's name, the refusal).
  /// Real-time safe (fixed buffers); blocks at most a few connect_timeout_s.
  RtdeConnect connect() noexcept;
  bool connected() const noexcept { return stream_.open() && started_; }
  void disconnect() noexcept;
  /// Reads what has arrived (waiting up to timeout_s for something); true
  /// with the newest state if a new one came. A closed or broken stream
  /// disconnects (counted). Real-time safe.
  bool poll(rtde::State& out, double timeout_s) noexcept;
  /// Writes the input registers; false if not sent. Real-time safe.
  bool send_inputs(std::int32_t keepalive, const double* q_rad) noexcept;
  /// Sends the servo program to the script port (a new TCP connection).
  bool send_script() noexcept;

  const RtdeCounters& counters() const noexcept { return counters_; }
  /// The controller's version (major, minor, bugfix, build), after connect().
  const std::array<std::uint32_t, 4>& controller_version() const noexcept { return version_; }
  /// What the last failed connect() found (a variable, the types answered).
  const char* detail() const noexcept { return detail_.data(); }
  /// The controller's last text message ("source: message").
  const char* last_text() const noexcept { return text_.data(); }
  const RtdeClientParams& params() const noexcept { return params_; }

 private:
  void close_stream() noexcept;  // closed, nothing buffered, not started
  RtdeConnect fail(RtdeConnect r, std::string_view detail = {}) noexcept;
  bool send_package(rtde::Type type, const std::uint8_t* payload, std::size_t size) noexcept;
  bool send_text(rtde::Type type, std::string_view text) noexcept;
  /// Waits for the reply of `type` (text messages taken meanwhile).
  bool await(rtde::Type type, rtde::Package& out) noexcept;
  void take_text(const rtde::Package& p) noexcept;

  RtdeClientParams params_;
  std::string outputs_, inputs_;
  sockaddr_in controller_{}, script_{};
  TcpStream stream_;
  rtde::Stream in_;
  bool started_ = false;
  std::uint8_t output_recipe_ = 0, input_recipe_ = 0;
  double last_timestamp_ = -1.0;
  std::array<std::uint32_t, 4> version_{};
  std::array<char, 160> detail_{}, text_{};
  std::array<std::uint8_t, rtde::kMaxPackageBytes> out_{};
  RtdeCounters counters_;
};

}  // namespace dangerfield::drivers
