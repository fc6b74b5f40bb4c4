boxes:
  café: {size: [0.05, 0.05, 0.1]}
