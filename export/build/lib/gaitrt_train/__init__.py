"""gaitrt-train: the paper's TCN, its baselines and the streaming TCN, trained on labelled
recordings and exported to ONNX for the gaitrt runtime. Needs PyTorch; the runtime does not."""
