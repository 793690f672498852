#include <malloc.h>

#include <iostream>

#include "client/app/view/view_app.hpp"

int main(int argc, char** argv) {
    // As in fovea-client: renders allocate large per-column buffers each time; keep them on a
    // reused heap rather than fresh mappings whose page faults cost more than the render.
    mallopt(M_MMAP_THRESHOLD, 1 << 30);
    mallopt(M_TRIM_THRESHOLD, 1 << 30);
    return fovea::client::view::run_view(argc, argv, std::cout, std::cerr);
}
