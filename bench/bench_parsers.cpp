// The device parsers per datagram, accepted and rejected: why the skeleton
// stream's fuzzer runs at a fraction of EGM's rate. EGM returns a status
// from reused protobuf messages; the skeleton parser builds a JSON DOM and
// rejects by throwing ConfigError with a formatted message.
#include <benchmark/benchmark.h>

#include <string>

#include "dangerfield/drivers/egm.hpp"
#include "dangerfield/io/skeleton_json.hpp"
#include "egm.pb.h"

namespace {

using namespace dangerfield;

std::string skeleton_frame() {
  Skeleton s = Skeleton::for_layout(SkeletonLayout::nite15());
  for (std::size_t i = 0; i < s.position.size(); ++i) {
    s.position[i] = Vec3(1.0 + 0.01 * static_cast<double>(i), 0.2, 1.0);
    s.confidence[i] = 1.0;
  }
  s.t_s = 12.345;
  return io::skeleton_json(s, SkeletonLayout::nite15());
}

void BM_ParseSkeletonAccepted(benchmark::State& state) {
  const SkeletonLayout layout = SkeletonLayout::nite15();
  const std::string frame = skeleton_frame();
  for (auto _ : state) benchmark::DoNotOptimize(io::parse_skeleton_json(frame, layout, "b", 0));
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * frame.size()));
}
BENCHMARK(BM_ParseSkeletonAccepted);

void BM_ParseSkeletonRejected(benchmark::State& state) {
  const SkeletonLayout layout = SkeletonLayout::nite15();
  std::string frame = skeleton_frame();
  frame.resize(frame.size() / 2);  // truncated: a syntax error half way
  for (auto _ : state) {
    try {
      benchmark::DoNotOptimize(io::parse_skeleton_json(frame, layout, "b", 0));
    } catch (const io::ConfigError& e) {
      benchmark::DoNotOptimize(e.what());
    }
  }
}
BENCHMARK(BM_ParseSkeletonRejected);

std::string egm_message() {
  abb::egm::EgmRobot msg;
  msg.mutable_header()->set_seqno(7);
  msg.mutable_header()->set_tm(28);
  for (int k = 0; k < 6; ++k) msg.mutable_feedback()->mutable_joints()->add_joints(10.0 * k);
  msg.mutable_motorstate()->set_state(abb::egm::EgmMotorState::MOTORS_ON);
  msg.mutable_mcistate()->set_state(abb::egm::EgmMCIState::MCI_RUNNING);
  msg.mutable_rapidexecstate()->set_state(abb::egm::EgmRapidCtrlExecState::RAPID_RUNNING);
  return msg.SerializeAsString();
}

void BM_ParseEgmAccepted(benchmark::State& state) {
  drivers::EgmCodec codec;
  drivers::EgmRobotState out;
  const std::string bytes = egm_message();
  for (auto _ : state)
    benchmark::DoNotOptimize(
        codec.parse(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size(), out));
}
BENCHMARK(BM_ParseEgmAccepted);

void BM_ParseEgmRejected(benchmark::State& state) {
  drivers::EgmCodec codec;
  drivers::EgmRobotState out;
  std::string bytes = egm_message();
  bytes.resize(bytes.size() / 2);
  for (auto _ : state)
    benchmark::DoNotOptimize(
        codec.parse(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size(), out));
}
BENCHMARK(BM_ParseEgmRejected);

}  // namespace
