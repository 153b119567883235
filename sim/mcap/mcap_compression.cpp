#include "sim/mcap/mcap_compression.hpp"

#include <lz4frame.h>
#include <zstd.h>

#include <cstring>

namespace demtrack::mcap {

struct Compressor::Contexts {
  ZSTD_CCtx* zstd = nullptr;
  ~Contexts() {
    if (zstd != nullptr) ZSTD_freeCCtx(zstd);
  }
};

Compressor::Compressor(Compression c, int level)
    : compression_(c), level_(level), ctx_(std::make_unique<Contexts>()) {
  if (c == Compression::zstd) ctx_->zstd = ZSTD_createCCtx();
}

Compressor::~Compressor() = default;

bool Compressor::compress(std::span<const std::uint8_t> in, std::vector<std::uint8_t>& out,
                          std::string& error) {
  switch (compression_) {
    case Compression::none: out.assign(in.begin(), in.end()); return true;
    case Compression::zstd: {
      if (ctx_->zstd == nullptr) {
        error = "zstd: could not create a compression context";
        return false;
      }
      out.resize(ZSTD_compressBound(in.size()));
      const std::size_t n =
          ZSTD_compressCCtx(ctx_->zstd, out.data(), out.size(), in.data(), in.size(),
                            level_ == 0 ? ZSTD_CLEVEL_DEFAULT : level_);
      if (ZSTD_isError(n)) {
        error = std::string("zstd compression failed: ") + ZSTD_getErrorName(n);
        return false;
      }
      out.resize(n);
      return true;
    }
    case Compression::lz4: {
      LZ4F_preferences_t prefs;
      std::memset(&prefs, 0, sizeof prefs);
      prefs.compressionLevel = level_;
      prefs.frameInfo.contentSize = in.size();
      out.resize(LZ4F_compressFrameBound(in.size(), &prefs));
      const std::size_t n =
          LZ4F_compressFrame(out.data(), out.size(), in.data(), in.size(), &prefs);
      if (LZ4F_isError(n)) {
        error = std::string("lz4 compression failed: ") + LZ4F_getErrorName(n);
        return false;
      }
      out.resize(n);
      return true;
    }
  }
  error = "unknown compression";
  return false;
}

namespace {

bool lz4_decompress(std::span<const std::uint8_t> in, std::vector<std::uint8_t>& out,
                    std::string& error) {
  LZ4F_dctx* dctx = nullptr;
  if (LZ4F_isError(LZ4F_createDecompressionContext(&dctx, LZ4F_VERSION))) {
    error = "lz4: could not create a decompression context";
    return false;
  }
  std::size_t in_pos = 0;
  std::size_t out_pos = 0;
  std::size_t hint = 1;
  bool ok = true;
  // Decode frame after frame until the input is used up; a frame that
  // produces more than the declared size is an error, not a reallocation.
  while (in_pos < in.size()) {
    std::size_t src_size = in.size() - in_pos;
    std::size_t dst_size = out.size() - out_pos;
    hint = LZ4F_decompress(dctx, out.data() + out_pos, &dst_size, in.data() + in_pos, &src_size,
                           nullptr);
    if (LZ4F_isError(hint)) {
      error = std::string("lz4 stream corrupt: ") + LZ4F_getErrorName(hint);
      ok = false;
      break;
    }
    in_pos += src_size;
    out_pos += dst_size;
    if (src_size == 0 && dst_size == 0) {
      error = "lz4 stream decodes to more bytes than the chunk declares";
      ok = false;
      break;
    }
  }
  if (ok && hint != 0) {
    error = "lz4 stream ends inside a frame";
    ok = false;
  }
  if (ok && out_pos != out.size()) {
    error = "lz4 stream decodes to " + std::to_string(out_pos) + " bytes, chunk declares " +
            std::to_string(out.size());
    ok = false;
  }
  LZ4F_freeDecompressionContext(dctx);
  return ok;
}

}  // namespace

bool decompress(std::string_view compression, std::span<const std::uint8_t> in,
                std::uint64_t uncompressed_size, std::uint64_t max_size,
                std::vector<std::uint8_t>& out, std::string& error) {
  if (uncompressed_size > max_size) {
    error = "chunk declares " + std::to_string(uncompressed_size) +
            " uncompressed bytes, above the limit of " + std::to_string(max_size);
    return false;
  }
  if (compression.empty()) {
    if (in.size() != uncompressed_size) {
      error = "uncompressed chunk stores " + std::to_string(in.size()) + " bytes but declares " +
              std::to_string(uncompressed_size);
      return false;
    }
    out.assign(in.begin(), in.end());
    return true;
  }
  if (compression == "zstd") {
    const unsigned long long declared = ZSTD_getFrameContentSize(in.data(), in.size());
    if (declared == ZSTD_CONTENTSIZE_ERROR) {
      error = "zstd stream corrupt: no valid frame header";
      return false;
    }
    if (declared != ZSTD_CONTENTSIZE_UNKNOWN && declared != uncompressed_size) {
      // Frame content sizes only cover the first frame; a single-frame
      // stream (what writers produce) must agree with the chunk header.
      if (ZSTD_findFrameCompressedSize(in.data(), in.size()) == in.size()) {
        error = "zstd frame declares " + std::to_string(declared) + " bytes, chunk declares " +
                std::to_string(uncompressed_size);
        return false;
      }
    }
    out.resize(static_cast<std::size_t>(uncompressed_size));
    // One decompression context per thread, reused: ZSTD_decompress would
    // allocate and initialise a fresh one (~100 KiB) for every chunk.
    struct DctxHolder {
      ZSTD_DCtx* dctx = ZSTD_createDCtx();
      ~DctxHolder() { ZSTD_freeDCtx(dctx); }
    };
    thread_local DctxHolder holder;
    const std::size_t n =
        holder.dctx != nullptr
            ? ZSTD_decompressDCtx(holder.dctx, out.data(), out.size(), in.data(), in.size())
            : ZSTD_decompress(out.data(), out.size(), in.data(), in.size());
    if (ZSTD_isError(n)) {
      error = std::string("zstd stream corrupt: ") + ZSTD_getErrorName(n);
      return false;
    }
    if (n != uncompressed_size) {
      error = "zstd stream decodes to " + std::to_string(n) + " bytes, chunk declares " +
              std::to_string(uncompressed_size);
      return false;
    }
    return true;
  }
  if (compression == "lz4") {
    out.resize(static_cast<std::size_t>(uncompressed_size));
    return lz4_decompress(in, out, error);
  }
  error = "unknown chunk compression \"" + std::string(compression) + "\"";
  return false;
}

}  // namespace demtrack::mcap
