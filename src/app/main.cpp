#include "app/cli.h"

int main(int argc, char** argv) { return lucent::cli::main(argc, argv); }
