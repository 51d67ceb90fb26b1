// Placeholder until the module's sources land; removed by then.
