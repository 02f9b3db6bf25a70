plant: {EI: abc}
