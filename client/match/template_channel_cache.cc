#include "client/match/template_channel_cache.h"

namespace navmark::client::match {

const TemplateChannels& TemplateChannelCache::Get(int64_t id, const uint8_t* patch,
                                                  features::ChannelKind kind) {
  auto it = entries_.find(id);
  if (it == entries_.end()) {
    it = entries_.emplace(id, Entry{TemplateChannelsFromPatch(patch, kind), frame_, kind}).first;
  } else if (it->second.kind != kind) {
    it->second = Entry{TemplateChannelsFromPatch(patch, kind), frame_, kind};
  }
  it->second.used = frame_;
  return it->second.channels;
}

void TemplateChannelCache::NextFrame() {
  ++frame_;
  if (entries_.size() <= capacity_) return;
  std::erase_if(entries_, [&](const auto& e) { return e.second.used < frame_ - 2; });
  // Still full: every entry is recent (a wide frame); start afresh rather than grow.
  if (entries_.size() > capacity_) entries_.clear();
}

}  // namespace navmark::client::match
