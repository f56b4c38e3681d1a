#include "mavlink/messages.h"

#include <algorithm>
#include <bit>
#include <cstring>
#include <string>

#include "mavlink/frame.h"

namespace fms::mavlink {

static_assert(std::endian::native == std::endian::little,
              "the payload is copied field by field as little-endian; a big-endian host would "
              "need the bytes of each element swapped");

namespace {

// The wire order (MAVLink's "field reordering"): the base fields sorted by the size of their
// element type, largest first, keeping the XML's order among equals; the extensions follow in
// the XML's order, unsorted.
std::vector<FieldInfo> wire_order(const std::vector<FieldInfo>& fields) {
  std::vector<FieldInfo> base, ext;
  for (const FieldInfo& f : fields) (f.extension ? ext : base).push_back(f);
  std::stable_sort(base.begin(), base.end(), [](const FieldInfo& a, const FieldInfo& b) {
    return a.element_size > b.element_size;
  });
  base.insert(base.end(), ext.begin(), ext.end());
  return base;
}

MessageInfo describe(std::uint32_t id, const char* name, std::vector<FieldInfo> fields) {
  MessageInfo m{id, name, std::move(fields), {}, 0, 0, 0};
  m.wire = wire_order(m.fields);
  for (const FieldInfo& f : m.fields) {
    m.max_length += f.size();
    if (!f.extension) m.base_length += f.size();
  }
  m.crc_extra = compute_crc_extra(name, m.fields);
  return m;
}

}  // namespace

// The specification's CRC_EXTRA: the X.25 checksum of the message name and a space, then for
// each base field in wire order its type and a space, its name and a space, and for an array
// the length as one byte; the extensions take no part. The type is the base type: the
// HEARTBEAT's "uint8_t_mavlink_version" counts as "uint8_t". The byte is the checksum's low
// byte XOR its high byte.
std::uint8_t compute_crc_extra(std::string_view name, const std::vector<FieldInfo>& fields) {
  Crc crc;
  crc.add(name);
  crc.add(" ");
  for (const FieldInfo& f : wire_order(fields)) {
    if (f.extension) continue;
    std::string_view type = f.type;
    if (type == "uint8_t_mavlink_version") type = "uint8_t";
    crc.add(type);
    crc.add(" ");
    crc.add(f.name);
    crc.add(" ");
    if (f.count) crc.add(static_cast<std::uint8_t>(f.count));
  }
  return static_cast<std::uint8_t>((crc.value() & 0xFF) ^ (crc.value() >> 8));
}

const std::vector<MessageInfo>& message_table() {
  static const std::vector<MessageInfo> kTable = [] {
    std::vector<MessageInfo> table;
#define FMS_MAVLINK_FIELD(ctype, xml, name, ext) \
  {xml, #name, sizeof(ctype), 0, ext != 0, offsetof(T, name)},
#define FMS_MAVLINK_ARRAY_FIELD(ctype, xml, name, n, ext) \
  {xml, #name, sizeof(ctype), n, ext != 0, offsetof(T, name)},
#define FMS_MAVLINK_DESCRIBE(msg_id, NAME, Type, FIELDS)                                \
  {                                                                                     \
    using T = Type;                                                                     \
    table.push_back(                                                                    \
        describe(msg_id, #NAME, {FIELDS(FMS_MAVLINK_FIELD, FMS_MAVLINK_ARRAY_FIELD)})); \
  }
    FMS_MAVLINK_MESSAGES(FMS_MAVLINK_DESCRIBE)
#undef FMS_MAVLINK_DESCRIBE
#undef FMS_MAVLINK_ARRAY_FIELD
#undef FMS_MAVLINK_FIELD
    return table;
  }();
  return kTable;
}

const MessageInfo* find_message(std::uint32_t id) {
  for (const MessageInfo& m : message_table())
    if (m.id == id) return &m;
  return nullptr;
}

std::vector<std::uint8_t> pack_payload(const MessageInfo& info, const void* message) {
  std::vector<std::uint8_t> out;
  out.reserve(info.max_length);
  const auto* bytes = static_cast<const std::uint8_t*>(message);
  for (const FieldInfo& f : info.wire)
    out.insert(out.end(), bytes + f.offset, bytes + f.offset + f.size());
  return out;
}

void unpack_payload(const MessageInfo& info, std::span<const std::uint8_t> payload, void* message) {
  std::vector<std::uint8_t> full(info.max_length, 0);  // MAVLink 2: missing bytes are zeros
  std::memcpy(full.data(), payload.data(), std::min(payload.size(), full.size()));
  auto* bytes = static_cast<std::uint8_t*>(message);
  std::size_t at = 0;
  for (const FieldInfo& f : info.wire) {
    std::memcpy(bytes + f.offset, full.data() + at, f.size());
    at += f.size();
  }
}

}  // namespace fms::mavlink
