// Serialisation of each MCAP record's content to and from bytes. Shared by
// the writer (encode), the reader and the recovery tool (decode).
//
// Every record has ONE definition below (`layout(Tag<R>)`): its opcode and
// its fields in wire order, each with its wire kind. Encoding and decoding
// are both derived from that list, so they cannot disagree, and adding a
// field is one line. A field's member type must be exactly its kind's type
// (checked at compile time), so a kind cannot silently truncate a value.
//
// encode: appends a complete record (opcode, u64 length, content).
// decode: parses a record's *content* (after the 9-byte prefix); returns
// false when a field does not fit in the content (the caller names the
// record and offset in its error). It never reads past `content`, and it
// allocates only in proportion to `content` (every length is checked
// against the bytes left before anything is reserved or copied).
// Extra trailing bytes are accepted, as the spec allows records to grow new
// fields; decode_exact rejects them.
#pragma once

#include <cstdint>
#include <map>
#include <span>
#include <string>
#include <tuple>
#include <type_traits>
#include <vector>

#include "sim/mcap/mcap_bytes.hpp"
#include "sim/mcap/mcap_format.hpp"

namespace demtrack::mcap::records {

using Bytes = std::vector<std::uint8_t>;
using View = std::span<const std::uint8_t>;

/// Message fields; `data` is a view (into the decoded content, or of the
/// caller's payload when encoding).
struct MessageView {
  std::uint16_t channel_id = 0;
  std::uint32_t sequence = 0;
  std::uint64_t log_time = 0;
  std::uint64_t publish_time = 0;
  View data;
};

/// A Chunk as on the wire: the header's fields, then the stored (possibly
/// compressed) records. The wire's compressed_size is `records.size()`;
/// the inherited ChunkHeader::compressed_size is neither written nor read
/// here (decode(View, ChunkHeader&, View&) fills it in).
struct ChunkRecord : ChunkHeader {
  View records;
};

/// An Attachment as decoded: `stored_crc` is the CRC field, `computed_crc`
/// the CRC of the preceding content bytes (compare when stored_crc != 0).
/// Encoding computes the CRC and ignores both.
struct AttachmentRecord : Attachment {
  std::uint32_t stored_crc = 0;
  std::uint32_t computed_crc = 0;
};

struct DataEnd {
  std::uint32_t data_section_crc = 0;  ///< 0 = not computed
};

/// Appends opcode and a u64 length placeholder; returns where the length is.
std::size_t begin_record(Bytes& out, Opcode op);
/// Fills in the length reserved by begin_record.
void end_record(Bytes& out, std::size_t length_at);

/// The wire kinds fields are made of, and how a field list encodes and
/// decodes. Internal to the layouts below.
namespace wire {

using bytes::In;
using bytes::Out;

/// Where an encoder writes, and where the current record's content began
/// (for fields computed over the preceding content, i.e. CRCs).
struct Sink {
  Out out;
  std::size_t content_start = 0;
};

// A kind is a value type with put/get; `size` is its wire size when fixed,
// 0 when variable.
template <class T>
struct Uint {
  using type = T;
  static constexpr std::size_t size = sizeof(T);
  static void put(Out& o, T v) { o.uint(v); }
  static bool get(In& in, T& v) { return in.uint(v); }
};
using U8 = Uint<std::uint8_t>;
using U16 = Uint<std::uint16_t>;
using U32 = Uint<std::uint32_t>;
using U64 = Uint<std::uint64_t>;

/// String: u32 byte length + UTF-8.
struct Str {
  using type = std::string;
  static constexpr std::size_t size = 0;
  static void put(Out& o, const std::string& s) { o.str(s); }
  static bool get(In& in, std::string& s) { return in.str(s); }
};

/// Bytes with a u32 (L = std::uint32_t) or u64 length prefix, copied (T =
/// a vector) or viewed in place (T = View).
template <class L, class T>
struct Sized {
  using type = T;
  static constexpr std::size_t size = 0;
  static void put(Out& o, View b) {
    Uint<L>::put(o, static_cast<L>(b.size()));
    o.raw(b);
  }
  static bool get(In& in, T& v) {
    L n = 0;
    View b;
    if (!Uint<L>::get(in, n) || !in.view(n, b)) return false;
    v.assign(b.begin(), b.end());
    return true;
  }
};
template <class L>
struct Sized<L, View> {
  using type = View;
  static constexpr std::size_t size = 0;
  static void put(Out& o, View b) { Sized<L, Bytes>::put(o, b); }
  static bool get(In& in, View& v) {
    L n = 0;
    return Uint<L>::get(in, n) && in.view(n, v);
  }
};
using Bytes32 = Sized<std::uint32_t, Bytes>;
using Bytes64 = Sized<std::uint64_t, Bytes>;
using View64 = Sized<std::uint64_t, View>;

/// The rest of the content, no length prefix (a Message's data).
struct Rest {
  using type = View;
  static constexpr std::size_t size = 0;
  static void put(Out& o, View b) { o.raw(b); }
  static bool get(In& in, View& v) { return in.view(in.remaining(), v); }
};

/// Map<K, V>: u32 byte length + key/value pairs. A repeated key keeps its
/// last value.
template <class K, class V>
struct Map32 {
  using type = std::map<typename K::type, typename V::type>;
  static constexpr std::size_t size = 0;
  static void put(Out& o, const type& m) {
    const std::size_t at = o.begin_length32();
    for (const auto& [k, v] : m) {
      K::put(o, k);
      V::put(o, v);
    }
    o.end_length32(at);
  }
  static bool get(In& in, type& m) {
    In inner({});
    if (!in.block32(inner)) return false;
    m.clear();
    while (inner.remaining() > 0) {
      typename K::type k{};
      typename V::type v{};
      if (!K::get(inner, k) || !V::get(inner, v)) return false;
      m[std::move(k)] = std::move(v);
    }
    return true;
  }
};

// Fields are empty types: which member and which kind are template
// arguments, so every offset and width is a compile-time constant wherever
// the compiler chooses not to inline.
template <class... F>
bool get_all(In& in, const std::tuple<F...>&, auto& r) {
  return (F::get(in, r) && ...);
}
template <class... F>
void put_all(Sink& s, const std::tuple<F...>&, const auto& r) {
  (F::put(s, r), ...);
}
/// Wire size of fields F if every one has a fixed size, else 0.
template <class... F>
constexpr std::size_t fixed_size = ((F::size != 0) && ...) ? (F::size + ... + 0) : 0;

template <class P>
struct member_of;
template <class S, class M>
struct member_of<M S::*> {
  using type = M;
};

/// The record member M, in kind K.
template <class K, auto M>
struct Field {
  static_assert(std::is_same_v<typename member_of<decltype(M)>::type, typename K::type>,
                "a field's member type must be its kind's");
  static constexpr std::size_t size = K::size;
  static void put(Sink& s, const auto& r) { K::put(s.out, r.*M); }
  static bool get(In& in, auto& r) { return K::get(in, r.*M); }
};
template <class K, auto M>
inline constexpr Field<K, M> field{};
// The common kinds by name, for a table that reads like the spec.
template <auto M>
inline constexpr Field<U8, M> u8{};
template <auto M>
inline constexpr Field<U16, M> u16{};
template <auto M>
inline constexpr Field<U32, M> u32{};
template <auto M>
inline constexpr Field<U64, M> u64{};
template <auto M>
inline constexpr Field<Str, M> str{};

/// Array<tuple>: u32 byte length + elements (the vector member M), each
/// the fields F.
template <auto M, class... F>
struct ArrayField {
  using E = typename member_of<decltype(M)>::type::value_type;
  static constexpr std::size_t size = 0;
  static constexpr std::tuple<F...> elem{};
  static void put(Sink& s, const auto& r) {
    const std::size_t at = s.out.begin_length32();
    for (const E& e : r.*M) put_all(s, elem, e);
    s.out.end_length32(at);
  }
  static bool get(In& in, auto& r) {
    In inner({});
    if (!in.block32(inner)) return false;
    constexpr std::size_t n = fixed_size<F...>;
    auto& v = r.*M;
    v.clear();
    if constexpr (n != 0) {
      if (inner.remaining() % n != 0) return false;
      v.reserve(inner.remaining() / n);  // bounded by the content's size
    }
    while (inner.remaining() > 0) {
      // Into a local first: stores into the vector could alias the
      // cursor, which would then be re-read after every field.
      E e{};
      if (!get_all(inner, elem, e)) return false;
      v.push_back(std::move(e));
    }
    return true;
  }
};
template <auto M, class... F>
constexpr ArrayField<M, F...> array32(F...) {
  return {};
}

/// u32 CRC-32 of the record's content before this field; decoding stores
/// the field in member Stored and the CRC of the bytes before it in
/// member Computed.
template <auto Stored, auto Computed>
struct Crc32Field {
  static constexpr std::size_t size = 4;
  static void put(Sink& s, const auto&) {
    const View before = s.out.since(s.content_start);
    U32::put(s.out, crc32(0, before.data(), before.size()));
  }
  static bool get(In& in, auto& r) {
    const View before = in.consumed();
    r.*Computed = crc32(0, before.data(), before.size());
    return U32::get(in, r.*Stored);
  }
};
template <auto Stored, auto Computed>
inline constexpr Crc32Field<Stored, Computed> crc32_of_preceding{};

/// A record's definition: its opcode and its fields in wire order.
template <class... F>
struct Layout {
  Opcode op;
  std::tuple<F...> fields;
};
template <class... F>
constexpr Layout<F...> record(Opcode op, F... fields) {
  return {op, {fields...}};
}

template <class R>
struct Tag {};

// ------------------------------------------------------------ the records
// https://mcap.dev/spec, field for field.

constexpr auto layout(Tag<Header>) {
  return record(Opcode::header, str<&Header::profile>, str<&Header::library>);
}
constexpr auto layout(Tag<Footer>) {
  return record(Opcode::footer, u64<&Footer::summary_start>, u64<&Footer::summary_offset_start>,
                u32<&Footer::summary_crc>);
}
constexpr auto layout(Tag<Schema>) {
  return record(Opcode::schema, u16<&Schema::id>, str<&Schema::name>, str<&Schema::encoding>,
                field<Bytes32, &Schema::data>);
}
constexpr auto layout(Tag<Channel>) {
  return record(Opcode::channel, u16<&Channel::id>, u16<&Channel::schema_id>, str<&Channel::topic>,
                str<&Channel::message_encoding>, field<Map32<Str, Str>, &Channel::metadata>);
}
constexpr auto layout(Tag<MessageView>) {
  return record(Opcode::message, u16<&MessageView::channel_id>, u32<&MessageView::sequence>,
                u64<&MessageView::log_time>, u64<&MessageView::publish_time>,
                field<Rest, &MessageView::data>);
}
constexpr auto layout(Tag<ChunkRecord>) {
  return record(Opcode::chunk, u64<&ChunkRecord::message_start_time>,
                u64<&ChunkRecord::message_end_time>, u64<&ChunkRecord::uncompressed_size>,
                u32<&ChunkRecord::uncompressed_crc>, str<&ChunkRecord::compression>,
                field<View64, &ChunkRecord::records>);
}
constexpr auto layout(Tag<MessageIndex>) {
  return record(Opcode::message_index, u16<&MessageIndex::channel_id>,
                array32<&MessageIndex::records>(u64<&MessageIndexEntry::log_time>,
                                                u64<&MessageIndexEntry::offset>));
}
constexpr auto layout(Tag<ChunkIndex>) {
  return record(Opcode::chunk_index, u64<&ChunkIndex::message_start_time>,
                u64<&ChunkIndex::message_end_time>, u64<&ChunkIndex::chunk_start_offset>,
                u64<&ChunkIndex::chunk_length>,
                field<Map32<U16, U64>, &ChunkIndex::message_index_offsets>,
                u64<&ChunkIndex::message_index_length>, str<&ChunkIndex::compression>,
                u64<&ChunkIndex::compressed_size>, u64<&ChunkIndex::uncompressed_size>);
}
constexpr auto layout(Tag<AttachmentRecord>) {
  using A = AttachmentRecord;
  return record(Opcode::attachment, u64<&A::log_time>, u64<&A::create_time>, str<&A::name>,
                str<&A::media_type>, field<Bytes64, &A::data>,
                crc32_of_preceding<&A::stored_crc, &A::computed_crc>);
}
constexpr auto layout(Tag<AttachmentIndex>) {
  using A = AttachmentIndex;
  return record(Opcode::attachment_index, u64<&A::offset>, u64<&A::length>, u64<&A::log_time>,
                u64<&A::create_time>, u64<&A::data_size>, str<&A::name>, str<&A::media_type>);
}
constexpr auto layout(Tag<Statistics>) {
  using S = Statistics;
  return record(Opcode::statistics, u64<&S::message_count>, u16<&S::schema_count>,
                u32<&S::channel_count>, u32<&S::attachment_count>, u32<&S::metadata_count>,
                u32<&S::chunk_count>, u64<&S::message_start_time>, u64<&S::message_end_time>,
                field<Map32<U16, U64>, &S::channel_message_counts>);
}
constexpr auto layout(Tag<Metadata>) {
  return record(Opcode::metadata, str<&Metadata::name>,
                field<Map32<Str, Str>, &Metadata::metadata>);
}
constexpr auto layout(Tag<MetadataIndex>) {
  return record(Opcode::metadata_index, u64<&MetadataIndex::offset>, u64<&MetadataIndex::length>,
                str<&MetadataIndex::name>);
}
constexpr auto layout(Tag<SummaryOffset>) {
  return record(Opcode::summary_offset, u8<&SummaryOffset::group_opcode>,
                u64<&SummaryOffset::group_start>, u64<&SummaryOffset::group_length>);
}
constexpr auto layout(Tag<DataEnd>) {
  return record(Opcode::data_end, u32<&DataEnd::data_section_crc>);
}

template <class... F>
constexpr std::size_t fixed_size_of(const Layout<F...>&) {
  return fixed_size<F...>;
}
static_assert(fixed_size_of(layout(Tag<Footer>{})) == kFooterContentSize);

/// Appends `r` as a complete record of R's layout; `r` may be a base of R
/// when the fields R adds are computed (an Attachment's CRC).
template <class R, class Obj>
void encode_as(Bytes& out, const Obj& r) {
  static constexpr auto l = layout(Tag<R>{});
  const std::size_t at = begin_record(out, l.op);
  Sink s{Out(out), at + 8};
  put_all(s, l.fields, r);
  end_record(out, at);
}

}  // namespace wire

/// A record type with a layout above.
template <class R>
concept Record = requires {
  wire::layout(wire::Tag<R>{});
};

/// Appends `r` as a complete record.
template <class R>
requires Record<R>
void encode(Bytes& out, const R& r) { wire::encode_as<R>(out, r); }
/// Attachment with its CRC computed over the preceding content fields.
void encode(Bytes& out, const Attachment& r);
/// Message with its data passed separately (no copy into a Message first).
void encode_message(Bytes& out, std::uint16_t channel_id, std::uint32_t sequence,
                    std::uint64_t log_time, std::uint64_t publish_time, View data);
/// Chunk whose (possibly compressed) records field is `records`; the
/// header's compressed_size is not used (the records' size is written).
void encode_chunk(Bytes& out, const ChunkHeader& h, View records);
void encode_data_end(Bytes& out, std::uint32_t data_section_crc);

/// Decodes a record's content into `r`; `used` is the bytes its fields took.
template <class R>
requires Record<R>
bool decode(View content, R& r, std::size_t& used) {
  static constexpr auto l = wire::layout(wire::Tag<R>{});
  bytes::In in(content);
  const bool ok = wire::get_all(in, l.fields, r);
  used = in.pos();
  return ok;
}
template <class R>
requires Record<R>
bool decode(View content, R& r) {
  std::size_t used = 0;
  return decode(content, r, used);
}
/// decode() that also fails when bytes follow the last field.
template <class R>
requires Record<R>
bool decode_exact(View content, R& r) {
  std::size_t used = 0;
  return decode(content, r, used) && used == content.size();
}
/// Chunk fields; `records` is a view of the stored (compressed) records.
bool decode(View content, ChunkHeader& h, View& records);
/// Attachment; see AttachmentRecord for the two CRCs.
bool decode(View content, Attachment& r, std::uint32_t& stored_crc, std::uint32_t& computed_crc);
bool decode_data_end(View content, std::uint32_t& data_section_crc);

}  // namespace demtrack::mcap::records
