#include <iostream>

#include "common/tool/tool_commands.hpp"

int main(int argc, char** argv) { return fovea::tool::run(argc, argv, std::cout, std::cerr); }
