"""The classical real-time recognizer of the second reference: strides from contact
detection, per-stride parameters, and a distance-weighted KNN deciding at each stride."""

from .knn import StrideKNN, load_stride_knn
from .stride_features import NAMES as STRIDE_FEATURES
from .stride_features import stride_table, stride_vector
from .strides import Stride, segment_strides

__all__ = ["STRIDE_FEATURES", "Stride", "StrideKNN", "load_stride_knn", "segment_strides", "stride_table", "stride_vector"]
