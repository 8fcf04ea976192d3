// The templates' oriented-gradient channels, computed once per landmark and kept while
// consecutive frames see the same ground (they do, for tens of frames): computing them is a
// large share of a frame's matching time, and a template's channels never change.
#pragma once

#include <cstdint>
#include <unordered_map>

#include "client/match/template_matcher.h"

namespace navmark::client::match {

class TemplateChannelCache {
 public:
  // About 31 kB per template: the default holds three frames' worth (1,200 templates, 38 MB).
  explicit TemplateChannelCache(size_t capacity = 1200) : capacity_(capacity) {}
  // Template `id`'s channels of `kind`, from `patch` (32 x 32 bytes) the first time.
  const TemplateChannels& Get(int64_t id, const uint8_t* patch,
                              features::ChannelKind kind = features::ChannelKind::kCfog);
  // Marks the start of a frame; templates unused for two frames go when the cache is full.
  void NextFrame();
  size_t size() const { return entries_.size(); }

 private:
  struct Entry {
    TemplateChannels channels;
    int64_t used = 0;
    features::ChannelKind kind = features::ChannelKind::kCfog;
  };
  size_t capacity_;
  int64_t frame_ = 0;
  std::unordered_map<int64_t, Entry> entries_;
};

}  // namespace navmark::client::match
