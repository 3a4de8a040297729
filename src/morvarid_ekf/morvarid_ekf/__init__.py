"""Extended Kalman filter over the Morvarid Fossen hull model."""
