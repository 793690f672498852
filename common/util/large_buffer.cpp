#include "common/util/large_buffer.hpp"

#include <sys/mman.h>

#include <cstring>

namespace fovea::common {

void* allocate_large(std::size_t bytes) {
    if (bytes < large_buffer_threshold) return std::memset(::operator new(bytes), 0, bytes);
    void* p = mmap(nullptr, bytes, PROT_READ | PROT_WRITE,
                   MAP_PRIVATE | MAP_ANONYMOUS | MAP_POPULATE, -1, 0);
    if (p == MAP_FAILED) throw std::bad_alloc();
    return p;
}

void deallocate_large(void* p, std::size_t bytes) {
    if (!p) return;
    if (bytes < large_buffer_threshold) {
        ::operator delete(p);
    } else {
        munmap(p, bytes);
    }
}

}  // namespace fovea::common
