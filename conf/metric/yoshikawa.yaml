name: yoshikawa
