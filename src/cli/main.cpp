#include <cstdio>
int main() { std::puts("crownlink-cli"); return 0; }
