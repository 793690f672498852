#include "server/served_volume.hpp"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>
#include <xxhash.h>

#include <bit>
#include <chrono>
#include <cmath>
#include <cstring>
#include <fstream>
#include <random>

#include "common/foveal/fovea.hpp"
#include "common/util/errors.hpp"
#include "common/volume/percentiles.hpp"
#include "common/volume/phantom.hpp"
#include "common/volume/volume_io.hpp"

namespace fovea::server {

namespace fs = std::filesystem;
using namespace fovea::common;

static_assert(std::endian::native == std::endian::little,
              "the cache layout is little-endian and read in place");

namespace {

constexpr std::array<char, 8> cache_magic{'F', 'V', 'C', 'A', 'C', 'H', 'E', '\0'};

std::size_t align64(std::size_t n) { return (n + 63) / 64 * 64; }

// Offsets of the arrays for a layout, and the total size: the reader recomputes them from the
// header instead of trusting stored offsets.
struct ArrayPlan {
    std::size_t approximation = cache_header_bytes;
    std::vector<std::size_t> levels;
    std::size_t total = 0;
};

ArrayPlan plan_for(const WaveletLayout& layout) {
    ArrayPlan plan;
    std::size_t at =
        align64(plan.approximation +
                4 * static_cast<std::size_t>(voxel_count(layout.approximation_dims())));
    for (int level = 0; level < layout.levels(); ++level) {
        plan.levels.push_back(at);
        at = align64(at + 4 * 7 * static_cast<std::size_t>(voxel_count(layout.nodes(level))));
    }
    plan.total = at;
    return plan;
}

template <class T>
void put(std::byte* base, std::size_t offset, const T& value) {
    std::memcpy(base + offset, &value, sizeof(T));
}
template <class T>
T get(const std::byte* base, std::size_t offset) {
    T value;
    std::memcpy(&value, base + offset, sizeof(T));
    return value;
}

// For log lines: 6 significant digits, no trailing zeros.
std::string short_number(double v, int digits = 6) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.*g", digits, v);
    return buf;
}

double seconds_since(std::chrono::steady_clock::time_point t0) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

std::string CacheKey::hex() const {
    char buf[33];
    std::snprintf(buf, sizeof buf, "%016llx%016llx", static_cast<unsigned long long>(words[0]),
                  static_cast<unsigned long long>(words[1]));
    return buf;
}

std::shared_ptr<const ServedVolume> ServedVolume::from_transform(
    const AnyWaveletVolume& any, std::pair<double, double> range, const CacheKey& key,
    std::optional<std::pair<double, double>> display) {
    std::shared_ptr<ServedVolume> served(new ServedVolume());
    std::visit(
        [&](const auto& wv) {
            using C = std::decay_t<decltype(wv.approximation()[0])>;
            const WaveletHeader& h = wv.header();
            const ArrayPlan plan = plan_for(h.layout);
            served->m_owned = LargeVector<std::byte>(plan.total);
            std::byte* base = served->m_owned.data();
            std::memcpy(base, cache_magic.data(), 8);
            put<std::uint32_t>(base, 8, cache_format_version);
            put<std::uint32_t>(base, 12, cache_header_bytes);
            put(base, 16, key.words[0]);
            put(base, 24, key.words[1]);
            for (int i = 0; i < 3; ++i)
                put<std::uint32_t>(base, 32 + 4 * i, std::uint32_t(h.layout.dims()[i]));
            put<std::uint8_t>(base, 44, std::uint8_t(h.layout.levels()));
            put<std::uint8_t>(base, 45, std::uint8_t(h.type));
            put<std::uint8_t>(base, 46,
                              std::uint8_t(std::is_same_v<C, float> ? proto::CoefficientType::f32
                                                                    : proto::CoefficientType::i32));
            for (int i = 0; i < 3; ++i) put(base, 48 + 8 * i, h.spacing[i]);
            for (int i = 0; i < 12; ++i) put(base, 72 + 8 * i, h.affine.m[i]);
            put(base, 168, range.first);
            put(base, 176, range.second);
            put(base, 184, display.value_or(range).first);
            put(base, 192, display.value_or(range).second);
            std::memcpy(base + plan.approximation, wv.approximation().data(),
                        wv.approximation().size_bytes());
            for (int level = 0; level < h.layout.levels(); ++level) {
                std::memcpy(base + plan.levels[level], wv.details(level).data(),
                            wv.details(level).size_bytes());
            }
            served->m_data = base;
            served->m_size = plan.total;
        },
        any);
    std::string why;
    FOVEA_CHECK(served->parse(&why));
    return served;
}

std::shared_ptr<const ServedVolume> ServedVolume::map_file(const fs::path& path,
                                                           const CacheKey& expected_key,
                                                           std::string* why) {
    const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0) {
        if (why) *why = path.string() + ": cannot open: " + std::strerror(errno);
        return nullptr;
    }
    struct stat st {};
    if (::fstat(fd, &st) != 0 || st.st_size < static_cast<off_t>(cache_header_bytes)) {
        ::close(fd);
        if (why) *why = path.string() + ": shorter than a cache header";
        return nullptr;
    }
    void* p = ::mmap(nullptr, static_cast<std::size_t>(st.st_size), PROT_READ, MAP_SHARED, fd, 0);
    ::close(fd);
    if (p == MAP_FAILED) {
        if (why) *why = path.string() + ": cannot map: " + std::strerror(errno);
        return nullptr;
    }
    std::shared_ptr<ServedVolume> served(new ServedVolume());
    served->m_data = static_cast<const std::byte*>(p);
    served->m_size = static_cast<std::size_t>(st.st_size);
    served->m_mapped = true;
    std::string reason;
    if (!served->parse(&reason)) {
        if (why) *why = path.string() + ": " + reason;
        return nullptr;
    }
    if (!(served->m_key == expected_key)) {
        if (why) *why = path.string() + ": key does not match its source";
        return nullptr;
    }
    ::madvise(const_cast<std::byte*>(served->m_data), served->m_size, MADV_WILLNEED);
    return served;
}

ServedVolume::~ServedVolume() {
    if (m_mapped && m_data) ::munmap(const_cast<std::byte*>(m_data), m_size);
}

bool ServedVolume::parse(std::string* why) {
    const std::byte* b = m_data;
    if (std::memcmp(b, cache_magic.data(), 8) != 0) {
        *why = "not a fovea cache file (bad magic)";
        return false;
    }
    const auto version = get<std::uint32_t>(b, 8);
    if (version != cache_format_version) {
        *why = "cache format version " + std::to_string(version) + ", this server writes " +
               std::to_string(cache_format_version);
        return false;
    }
    if (get<std::uint32_t>(b, 12) != cache_header_bytes) {
        *why = "unexpected header size";
        return false;
    }
    m_key.words = {get<std::uint64_t>(b, 16), get<std::uint64_t>(b, 24)};
    Dims3 dims{};
    for (int i = 0; i < 3; ++i) dims[i] = get<std::uint32_t>(b, 32 + 4 * i);
    const int levels = get<std::uint8_t>(b, 44);
    const auto type = get<std::uint8_t>(b, 45);
    const auto coefficients = get<std::uint8_t>(b, 46);
    if (type > std::uint8_t(ScalarType::f32) || coefficients > 1 ||
        (coefficients == 1) != (type == std::uint8_t(ScalarType::f32))) {
        *why = "bad scalar or coefficient type";
        return false;
    }
    try {
        m_header.layout = WaveletLayout(dims, levels);
    } catch (const std::exception& e) {
        *why = std::string("bad layout: ") + e.what();
        return false;
    }
    m_header.type = static_cast<ScalarType>(type);
    m_coefficients = static_cast<proto::CoefficientType>(coefficients);
    for (int i = 0; i < 3; ++i) m_header.spacing[i] = get<double>(b, 48 + 8 * i);
    for (int i = 0; i < 12; ++i) m_header.affine.m[i] = get<double>(b, 72 + 8 * i);
    m_range = {get<double>(b, 168), get<double>(b, 176)};
    m_display = {get<double>(b, 184), get<double>(b, 192)};
    // What Opened and DatasetList promise of the display range (PROTOCOL.md §3.4, §3.6).
    // Written as "not outside", so a source whose value range is NaN (a float file of NaNs,
    // which Opened then refuses at the client as before) still maps.
    if (!std::isfinite(m_display.first) || !std::isfinite(m_display.second) ||
        m_display.first > m_display.second || m_display.first < m_range.first ||
        m_display.second > m_range.second) {
        *why = "display range is not finite and ordered inside the value range";
        return false;
    }
    const ArrayPlan plan = plan_for(m_header.layout);
    if (plan.total != m_size) {
        *why = "size " + std::to_string(m_size) + " bytes, the layout needs " +
               std::to_string(plan.total);
        return false;
    }
    m_approximation_offset = plan.approximation;
    m_level_offsets = plan.levels;
    m_total_nodes = volume_level_grid(m_header.layout).total_nodes();
    return true;
}

TransformCache::TransformCache(fs::path folder, Log log)
    : m_folder(std::move(folder)), m_log(std::move(log)) {}

CacheKey TransformCache::key_for(const std::string& source, int levels) {
    return key_for(source, "levels=" + std::to_string(levels));
}

CacheKey TransformCache::key_for(const std::string& source, const std::string& parameters) {
    const std::unique_ptr<XXH3_state_t, decltype(&XXH3_freeState)> state(XXH3_createState(),
                                                                         &XXH3_freeState);
    FOVEA_CHECK(state != nullptr);
    XXH3_128bits_reset(state.get());
    auto update = [&](const void* data, std::size_t n) {
        XXH3_128bits_update(state.get(), data, n);
    };
    const std::string params =
        "fovea-cache/" + std::to_string(cache_format_version) + "/" + parameters;
    update(params.data(), params.size());
    auto hash_file = [&](const fs::path& path) {
        std::ifstream in(path, std::ios::binary);
        if (!in) throw FormatError(path.string() + ": cannot read");
        std::vector<char> buffer(1 << 20);
        while (in) {
            in.read(buffer.data(), static_cast<std::streamsize>(buffer.size()));
            update(buffer.data(), static_cast<std::size_t>(in.gcount()));
        }
    };
    if (is_phantom_spec(source)) {
        update(source.data(), source.size());
    } else if (fs::is_directory(source)) {
        std::vector<fs::path> files;
        for (const auto& f : fs::directory_iterator(source)) files.push_back(f.path());
        std::sort(files.begin(), files.end());
        for (const auto& f : files) {
            const std::string name = f.filename().string();
            update(name.data(), name.size() + 1);
            if (fs::is_regular_file(f)) hash_file(f);
        }
    } else {
        hash_file(source);
        // A MetaImage header's samples live in the file it names.
        if (fs::path(source).extension() == ".mhd") {
            if (const auto data = metaimage_data_file(source)) hash_file(*data);
        }
        // A raw file's meaning lives in its sidecar too.
        if (fs::path(source).extension() == ".raw") {
            for (const fs::path& sidecar :
                 {fs::path(source + ".json"), fs::path(source).replace_extension(".json")}) {
                if (fs::exists(sidecar)) hash_file(sidecar);
            }
        }
    }
    const XXH128_hash_t h = XXH3_128bits_digest(state.get());
    return CacheKey{{h.high64, h.low64}};
}

std::shared_ptr<const ServedVolume> TransformCache::load(const CatalogEntry& entry, int levels) {
    const auto t0 = std::chrono::steady_clock::now();
    const CacheKey key = key_for(entry.source, levels);
    const fs::path file =
        m_folder.empty() ? fs::path() : m_folder / (entry.name + "." + key.hex() + ".fvc");
    if (!file.empty() && fs::exists(file)) {
        std::string why;
        if (auto served = ServedVolume::map_file(file, key, &why)) {
            m_log("cache: " + entry.name + " mapped from " + file.string());
            return served;
        }
        m_log("cache: " + why + "; rebuilding");
    }

    m_log("preprocessing " + entry.name + ": reading " + entry.source);
    const Volume volume = load_volume(entry.source);
    const int L = levels < 0 ? WaveletLayout::default_levels(volume.dims()) : levels;
    m_log("preprocessing " + entry.name + ": " + std::to_string(volume.dims()[0]) + "x" +
          std::to_string(volume.dims()[1]) + "x" + std::to_string(volume.dims()[2]) + " " +
          std::string(to_string(volume.type())) + ", transforming with L = " + std::to_string(L));
    const auto range = volume.value_range();
    const auto t_percentiles = std::chrono::steady_clock::now();
    auto display = value_percentiles(volume, display_lo_percent, display_hi_percent);
    // Percentiles of the finite samples lie inside any range of them all; (0, 0) comes back
    // for a volume without a finite sample, which is kept when its range says nothing (NaN).
    if (display.first < range.first || display.second > range.second) display = range;
    m_log("preprocessing " + entry.name + ": display range " + short_number(display.first) + ".." +
          short_number(display.second) + " (" + short_number(display_lo_percent) + "–" +
          short_number(display_hi_percent) + " % percentiles, " +
          short_number(seconds_since(t_percentiles), 3) + " s)");
    auto served = ServedVolume::from_transform(forward_transform(volume, L), range, key, display);

    if (!file.empty()) {
        // Write under a temporary name and rename, so no reader sees half a file; a read-only
        // folder (a shared cache) just means serving from memory.
        std::error_code ec;
        fs::create_directories(m_folder, ec);
        std::random_device rd;
        const fs::path tmp =
            file.string() + ".tmp." + std::to_string(::getpid()) + "." + std::to_string(rd());
        {
            std::ofstream out(tmp, std::ios::binary);
            if (out) {
                out.write(reinterpret_cast<const char*>(served->bytes().data()),
                          static_cast<std::streamsize>(served->bytes().size()));
            }
            if (!out) {
                m_log("cache: cannot write " + tmp.string() + "; serving " + entry.name +
                      " from memory");
                fs::remove(tmp, ec);
                return served;
            }
        }
        fs::rename(tmp, file, ec);
        if (ec) {
            m_log("cache: cannot rename into " + file.string() + ": " + ec.message());
            fs::remove(tmp, ec);
            return served;
        }
        // Older caches of the same data set are stale now.
        for (const auto& f : fs::directory_iterator(m_folder, ec)) {
            const std::string n = f.path().filename().string();
            if (f.path() != file && n.starts_with(entry.name + ".") && n.ends_with(".fvc") &&
                n.size() == entry.name.size() + 1 + 32 + 4) {
                fs::remove(f.path(), ec);
            }
        }
        std::string why;
        if (auto mapped = ServedVolume::map_file(file, key, &why)) served = mapped;
    }
    m_log("preprocessing " + entry.name + ": done in " +
          std::to_string(seconds_since(t0)).substr(0, 5) + " s");
    return served;
}

}  // namespace fovea::server
