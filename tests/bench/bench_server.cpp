// Server figures (issue 3), printed as a table: bytes per node and compression ratio of node
// batches at zstd levels 1, 3, 9; loopback throughput for 1, 8 and 32 clients; time from
// Open to the first NodeBatch. Run by scripts/bench.sh; medians of the repetitions.
//
//   bench_server [--repetitions N]

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <thread>

#include "client/net/connection.hpp"
#include "common/foveal/fovea.hpp"
#include "common/foveal/foveal_scheduler.hpp"
#include "common/volume/phantom.hpp"
#include "common/volume/volume_io.hpp"
#include "proto/node_codec.hpp"
#include "server/server.hpp"

namespace {

using namespace fovea;
using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;

double median(std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v.empty() ? 0 : v[v.size() / 2];
}

double seconds_since(Clock::time_point t0) {
    return std::chrono::duration<double>(Clock::now() - t0).count();
}

struct Named {
    std::string name;
    std::string source;
};

std::vector<Named> data_sets() {
    const std::string dir = FOVEA_DATASETS_DIR;
    return {{"ch2", dir + "/ch2.nii.gz"},
            {"brainsmall", dir + "/brainsmall.den"},
            {"shepp-logan-256", "phantom:shepp-logan:256"}};
}

void codec_table() {
    std::printf("\n## NodeBatch payloads: whole stream in 4096-node batches, scheduler order\n\n");
    std::printf(
        "| data set | nodes | zstd level | bytes/node | ratio vs 28 B/node | encode MB/s |\n");
    std::printf("|---|---|---|---|---|---|\n");
    for (const auto& d : data_sets()) {
        const common::Volume v = common::load_volume(d.source);
        const auto wv = common::WaveletVolume<std::int32_t>::forward(v);
        common::FovealScheduler<3> s(
            common::volume_level_grid(wv.layout()),
            common::fovea_from_voxel({v.dims()[0] / 2, v.dims()[1] / 2, v.dims()[2] / 2}));
        std::vector<std::vector<common::NodeKey>> batches;
        std::vector<common::ScheduledNode<3>> out;
        while (s.next(out, 4096) > 0) {
            std::vector<common::NodeKey> keys;
            for (const auto& n : out) keys.push_back({n.level, n.position});
            batches.push_back(std::move(keys));
            out.clear();
        }
        for (int level : {1, 3, 9}) {
            std::size_t bytes = 0, nodes = 0;
            std::vector<std::int32_t> coefficients;
            const auto t0 = Clock::now();
            for (const auto& keys : batches) {
                coefficients.clear();
                for (const auto& k : keys) {
                    const auto d7 = wv.node(k);
                    coefficients.insert(coefficients.end(), d7.begin(), d7.end());
                }
                bytes +=
                    proto::encode_node_block<std::int32_t>(keys, coefficients, 0, level).size();
                nodes += keys.size();
            }
            const double s_enc = seconds_since(t0);
            std::printf("| %s | %zu | %d | %.2f | %.1f | %.0f |\n", d.name.c_str(), nodes, level,
                        double(bytes) / double(nodes), 28.0 * double(nodes) / double(bytes),
                        28.0 * double(nodes) / 1e6 / s_enc);
        }
    }
}

// Reads frames and counts nodes without decoding coefficients: the client side of the
// throughput figure should cost as little as possible, since it shares the two cores.
std::uint64_t drain(client::Connection& c) {
    std::uint64_t nodes = 0;
    while (true) {
        proto::Message m = c.receive(120s);
        if (std::holds_alternative<proto::Done>(m)) return nodes;
        if (auto* b = std::get_if<proto::NodeBatch>(&m)) nodes += b->node_count;
        if (auto* e = std::get_if<proto::Error>(&m)) {
            throw std::runtime_error("server error: " + e->sentence);
        }
    }
}

void open_stream(client::Connection& c, const std::string& dataset, common::Position3 voxel,
                 std::uint16_t version) {
    // Version 1 gets zstd blocks (PROTOCOL.md §4.1), version 2 the modelled encoding (§4.6).
    c.send(proto::Hello{1, version, "bench", ""});
    (void)c.receive(10s);
    proto::Open open;
    open.dataset = dataset;
    open.fovea = {proto::FoveaKind::voxel, {double(voxel[0]), double(voxel[1]), double(voxel[2])}};
    c.send(open);
    (void)c.receive(10s);  // Opened
}

void throughput_table(std::uint16_t port, int repetitions) {
    std::printf(
        "\n## Loopback throughput, every client streams ch2 to the end (1,035,837 nodes)\n\n");
    std::printf("| encoding | clients | coefficient MB/s (4 B each) | nodes/s | wall s |\n"
                "|---|---|---|---|---|\n");
    for (std::uint16_t version : {1, 2})
    for (int clients : {1, 8, 32}) {
        std::vector<double> rates, walls;
        std::uint64_t nodes_total = 0;
        for (int rep = 0; rep < repetitions; ++rep) {
            // The clock starts before the first connect: the server streams from Open on.
            std::vector<std::uint64_t> counts(clients);
            const auto t0 = Clock::now();
            std::vector<std::thread> threads;
            for (int i = 0; i < clients; ++i) {
                threads.emplace_back([&, i] {
                    auto c = client::Connection::connect("127.0.0.1", port, 5s);
                    open_stream(*c, "ch2", {(i * 13) % 181, (i * 29) % 217, (i * 7) % 181},
                                version);
                    counts[i] = drain(*c);
                });
            }
            for (auto& t : threads) t.join();
            const double wall = seconds_since(t0);
            nodes_total = 0;
            for (auto n : counts) nodes_total += n;
            rates.push_back(double(nodes_total) / wall);
            walls.push_back(wall);
        }
        const double nodes_per_s = median(rates);
        std::printf("| %s | %d | %.0f | %.2f M | %.2f |\n",
                    version == 1 ? "zstd blocks (v1)" : "modelled (v2)", clients,
                    nodes_per_s * 28 / 1e6, nodes_per_s / 1e6, median(walls));
    }
}

void first_batch_table(std::uint16_t port, int repetitions) {
    std::vector<double> open_to_batch, connect_to_batch;
    for (int rep = 0; rep < std::max(repetitions, 20); ++rep) {
        const auto t0 = Clock::now();
        auto c = client::Connection::connect("127.0.0.1", port, 5s);
        c->send(proto::Hello{1, 1, "bench", ""});
        (void)c->receive(10s);
        proto::Open open;
        open.dataset = "ch2";
        open.fovea = {proto::FoveaKind::voxel, {90, 108, 90}};
        const auto t1 = Clock::now();
        c->send(open);
        (void)c->receive(10s);  // Opened
        proto::Message m = c->receive(10s);
        if (!std::holds_alternative<proto::NodeBatch>(m)) throw std::runtime_error("no batch");
        open_to_batch.push_back(seconds_since(t1) * 1e3);
        connect_to_batch.push_back(seconds_since(t0) * 1e3);
        c->send(proto::Close{});
    }
    std::printf("\n## First NodeBatch (ch2, cached), median of %zu\n\n", open_to_batch.size());
    std::printf("| from | ms |\n|---|---|\n| Open sent | %.2f |\n| connect | %.2f |\n",
                median(open_to_batch), median(connect_to_batch));
}

}  // namespace

int main(int argc, char** argv) {
    int repetitions = 3;
    for (int i = 1; i + 1 < argc; ++i) {
        if (std::strcmp(argv[i], "--repetitions") == 0) repetitions = std::atoi(argv[i + 1]);
    }
    try {
        codec_table();
        auto context = std::make_shared<server::ServerContext>();
        context->config.port = 0;
        context->config.threads = 2;
        context->config.max_clients = 1000;
        context->config.max_per_address = 0;  // every bench client comes from 127.0.0.1
        context->log = [](const std::string& line) {
            if (std::getenv("FOVEA_BENCH_LOG")) std::fprintf(stderr, "%s\n", line.c_str());
        };
        server::TransformCache cache({}, context->log);
        const server::CatalogEntry ch2{"ch2", proto::DatasetKind::volume,
                                       std::string(FOVEA_DATASETS_DIR) + "/ch2.nii.gz"};
        context->catalog = server::Catalog::scan(FOVEA_DATASETS_DIR);
        context->volumes["ch2"] = cache.load(ch2, -1);
        server::Server srv(context);
        srv.listen();
        std::thread runner([&] { srv.run(false); });
        first_batch_table(srv.port(), repetitions);
        throughput_table(srv.port(), repetitions);
        srv.stop();
        runner.join();
        return 0;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "bench_server: %s\n", e.what());
        return 1;
    }
}
