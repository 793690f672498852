#include <iostream>

#include "client/app/headless.hpp"

int main(int argc, char** argv) {
    return fovea::client::run_headless(argc, argv, std::cin, std::cout, std::cerr);
}
