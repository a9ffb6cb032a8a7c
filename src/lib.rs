//! hydrobond facade
