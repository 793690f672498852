#include <malloc.h>

#include <iostream>

#include "client/app/headless.hpp"

int main(int argc, char** argv) {
    // Frames allocate large per-column buffers; glibc would map and unmap them each time, and
    // on the VMs fovea runs on the fresh page faults cost more than the frame. Keep them on a
    // reused heap instead.
    mallopt(M_MMAP_THRESHOLD, 1 << 30);
    mallopt(M_TRIM_THRESHOLD, 1 << 30);
    return fovea::client::run_headless(argc, argv, std::cin, std::cout, std::cerr);
}
