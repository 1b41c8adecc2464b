#include "host/gpu/gaussian_model.hpp"

#include "engine/error.hpp"

#include <fmt/format.h>

namespace e2egs::host {

using engine::BufferRange;
using shared::GaussianParams;

GaussianModel::GaussianModel(const engine::Context& context, uint32_t capacity)
    : context_(context), capacity_(capacity) {
  if (capacity == 0) throw engine::EngineError("Gaussian model: capacity must be at least 1");
  for (int k = 0; k < 2; ++k) {
    params_[k] = engine::device_buffer<GaussianParams>(context, capacity, fmt::format("gaussian params {}", k));
    first_moments_[k] = engine::device_buffer<GaussianParams>(context, capacity, fmt::format("gaussian adam m {}", k));
    second_moments_[k] = engine::device_buffer<GaussianParams>(context, capacity, fmt::format("gaussian adam v {}", k));
  }
  gradients_ = engine::device_buffer<GaussianParams>(context, capacity, "gaussian gradients");
  stats_ = engine::device_buffer<shared::GaussianStats>(context, capacity, "gaussian density stats");
  engine::CommandBatch batch(context);
  for (const engine::Buffer* b : {&params_[0], &params_[1], &first_moments_[0], &first_moments_[1], &second_moments_[0],
                                  &second_moments_[1], &gradients_, &stats_})
    batch.fill(BufferRange(*b), 0);
  batch.submit_and_wait();
}

void GaussianModel::check_count(size_t entries, const char* what) const {
  if (entries != count_)
    throw engine::EngineError(fmt::format("Gaussian model: {} has {} entries, the model holds {}", what, entries, count_));
}

void GaussianModel::upload(std::span<const GaussianParams> params) {
  if (params.size() > capacity_)
    throw engine::EngineError(
        fmt::format("Gaussian model: {} Gaussians exceed the capacity of {}", params.size(), capacity_));
  {
    engine::CommandBatch batch(context_);
    for (const engine::Buffer* b : {&first_moments(), &second_moments(), &gradients(), &stats()})
      batch.fill(BufferRange(*b), 0);
    batch.submit_and_wait();
  }
  if (!params.empty()) engine::upload(context_, this->params(), params);
  count_ = static_cast<uint32_t>(params.size());
}

void GaussianModel::append(std::span<const GaussianParams> params) {
  if (params.size() > capacity_ - count_)
    throw engine::EngineError(fmt::format("Gaussian model: {} more Gaussians exceed the capacity of {} ({} live)",
                                          params.size(), capacity_, count_));
  if (params.empty()) return;
  const VkDeviceSize offset = VkDeviceSize{count_} * sizeof(GaussianParams);
  {
    engine::CommandBatch batch(context_);
    for (const engine::Buffer* b : {&first_moments(), &second_moments(), &gradients()})
      batch.fill(BufferRange(*b, offset, params.size() * sizeof(GaussianParams)), 0);
    batch.fill(BufferRange(stats(), VkDeviceSize{count_} * sizeof(shared::GaussianStats),
                           params.size() * sizeof(shared::GaussianStats)),
               0);
    batch.submit_and_wait();
  }
  engine::upload(context_, this->params(), params, offset);
  count_ += static_cast<uint32_t>(params.size());
}

void GaussianModel::upload_moments(std::span<const GaussianParams> first, std::span<const GaussianParams> second) {
  check_count(first.size(), "the first moments");
  check_count(second.size(), "the second moments");
  if (count_ == 0) return;
  engine::upload(context_, first_moments(), first);
  engine::upload(context_, second_moments(), second);
}

void GaussianModel::upload_gradients(std::span<const GaussianParams> gradients) {
  check_count(gradients.size(), "the gradients");
  if (count_ > 0) engine::upload(context_, gradients_, gradients);
}

void GaussianModel::upload_stats(std::span<const shared::GaussianStats> stats) {
  check_count(stats.size(), "the density statistics");
  if (count_ > 0) engine::upload(context_, stats_, stats);
}

std::vector<GaussianParams> GaussianModel::download() const {
  return engine::download<GaussianParams>(context_, params(), count_);
}
std::vector<GaussianParams> GaussianModel::download_gradients() const {
  return engine::download<GaussianParams>(context_, gradients_, count_);
}
std::vector<GaussianParams> GaussianModel::download_first_moments() const {
  return engine::download<GaussianParams>(context_, first_moments(), count_);
}
std::vector<GaussianParams> GaussianModel::download_second_moments() const {
  return engine::download<GaussianParams>(context_, second_moments(), count_);
}
std::vector<shared::GaussianStats> GaussianModel::download_stats() const {
  return engine::download<shared::GaussianStats>(context_, stats_, count_);
}

void GaussianModel::record_clear_gradients(engine::CommandBatch& batch) const {
  if (count_ > 0) batch.fill(BufferRange(gradients_, 0, VkDeviceSize{count_} * sizeof(GaussianParams)), 0);
}

void GaussianModel::swap_in_spare(uint32_t count) noexcept {
  live_ = 1 - live_;
  count_ = count;
}

}  // namespace e2egs::host
