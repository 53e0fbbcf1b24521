#include <cstdio>
int main() { std::puts("crownlink"); return 0; }
