name: tracking
